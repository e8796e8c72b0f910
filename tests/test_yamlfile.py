"""offsetik.yamlfile: YAML read from the C parser's events with a bound on alias expansion.

The reference is PyYAML's own ``yaml.safe_load`` (its composer and constructor): every
document, generated or written by hand, must load to the same values (types included), and
the aliases' expansion must be counted as PyYAML's node graph counts it (by a recursion in
this test)."""

from __future__ import annotations

import datetime
import math
import time

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from offsetik import yamlfile


class Refused(Exception):
    pass


def load(text: str, limit: int = 100_000):
    return yamlfile.load(text, max_alias_nodes=limit, error=Refused)


def _same(a, b) -> bool:
    """Equal values of equal types, NaN equal to NaN, -0.0 told from 0.0."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b))
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    return a == b


scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                    st.sampled_from(["yes", "No", "null", "~", "0x1F", "012", "1_000", "1e5", "1.0e+5",
                                     ".5", "-.inf", "1:30", "2001-12-14", "<<", "=", "- x", ": y"]),
                    st.dates(datetime.date(1900, 1, 1), datetime.date(2100, 1, 1)))
documents = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=6), inner, max_size=5)), max_leaves=40)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(doc=documents, style=st.sampled_from([None, True, False]))
def test_any_dumped_document_loads_as_pyyaml_loads_it(doc, style):
    text = yaml.safe_dump(doc, default_flow_style=style)
    assert _same(load(text), yaml.safe_load(text)), text


HAND = ["", "a", "1", "-0", "012", "0x1F", "0o17", "1_000", "1.5", "1.0e5", "1.0e+5", ".5", "-.inf", ".NaN",
        "1:30", "190:20:30.15", "yes", "No", "on", "OFF", "null", "~", "Null", "2001-12-14",
        "2001-12-14t21:59:43.10-05:00", "'1.5'", '"x\\ty"', "[1, 2, {a: b}]", "a: &x [1, 2]\nb: *x\n",
        "<<: {a: 1}\nb: 2", "base: &b {x: 1}\nderived: {<<: *b, y: 2}", "a: !!float 1", "a: !!str 1",
        "? [1, 2]\n: x", "--- 1\n--- 2", "x: 1\nx: 2", "+1.5", "+12", "1e5", "0.", "-1.", "00",
        "0b101", "True", "- =\n", "? a", "[]", "{}", "- - - a\n", "! a", "a: |\n  text\n  more\n",
        "a: >\n folded\n text\n", "- &a 1\n- *a\n- &b [*a, *a]\n- *b", "{a: [1, *x]}", "- &a x\n- &a y"]


@pytest.mark.parametrize("text", HAND)
def test_written_documents_load_as_pyyaml_loads_them_or_fail_alike(text):
    try:
        ref = ("value", yaml.safe_load(text))
    except yaml.YAMLError as exc:
        ref = ("error", type(exc).__name__)
    try:
        got = ("value", load(text))
    except yaml.YAMLError as exc:
        got = ("error", type(exc).__name__)
    assert ref[0] == got[0] and (_same(ref[1], got[1]) if ref[0] == "value" else ref[1] == got[1]), (ref, got)


def _expanded(node, memo=None) -> int:
    """Nodes of ``node`` with every alias expanded (PyYAML's node graph, by recursion)."""
    if isinstance(node, yaml.ScalarNode):
        return 1
    kids = [x for pair in node.value for x in pair] if isinstance(node, yaml.MappingNode) else node.value
    return 1 + sum(_expanded(k) for k in kids)


def _distinct(node, seen=None) -> int:
    seen = set() if seen is None else seen
    if id(node) in seen:
        return 0
    seen.add(id(node))
    if isinstance(node, yaml.ScalarNode):
        return 1
    kids = [x for pair in node.value for x in pair] if isinstance(node, yaml.MappingNode) else node.value
    return 1 + sum(_distinct(k, seen) for k in kids)


@pytest.mark.parametrize("text", [
    "- &a [1, 2, 3]\n- *a\n- *a\n- &b [*a, *a]\n- *b\n",
    "a: &x {p: [1, 2], q: 3}\nb: [*x, *x]\nc: {k: *x}\n",
    "- &s 1\n- [*s, *s, *s]\n- &m {*s : *s}\n- *m\n",
])
def test_the_bound_is_exactly_the_repeated_nodes_of_the_graph(text):
    node = yaml.compose(text, Loader=yaml.SafeLoader)
    repeated = _expanded(node) - _distinct(node)
    assert repeated > 0
    assert _same(load(text, repeated), yaml.safe_load(text))
    with pytest.raises(Refused, match="aliases repeat more than"):
        load(text, repeated - 1)


def _bomb(levels: int) -> str:
    defs = ["&a0 [x, x, x, x, x, x, x, x, x]"]
    defs += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return "bomb: [" + ", ".join(defs) + "]\n"


def test_a_bomb_is_refused_as_soon_as_the_bound_is_passed():
    t0 = time.perf_counter()
    with pytest.raises(Refused, match="more than 100000"):
        load(_bomb(12))  # 9**12 nodes once expanded, in 200 bytes
    assert time.perf_counter() - t0 < 1.0
    with pytest.raises(Refused, match="recursive"):
        load("a: &o [1, *o]\n")


def test_plain_documents_never_take_pyyamls_constructor(monkeypatch):
    """The event loop builds the common document itself (the constructor is the slow part)."""
    def no(*a, **k):
        raise AssertionError("the fallback was used")

    monkeypatch.setattr(yamlfile, "_from_nodes", no)
    text = yaml.safe_dump({"obstacles": [{"name": f"b{i}", "box": [0.1, 0.2, 0.3],
                                          "pose": {"xyz": [i, 0, 0], "rpy": [0, 0, 0.5]}} for i in range(50)]},
                          default_flow_style=None)
    assert _same(load(text), yaml.safe_load(text))
    assert _same(load("- &p [1.5, 2]\n- *p\n"), [[1.5, 2], [1.5, 2]])


# ----------------------------------------------------------------------------- the line reader
def _lines_or_unusual(text: str):
    """What the line reader makes of ``text``: ("value", v) or ("unusual",)."""
    try:
        return ("value", yamlfile._from_lines(text, yaml.CSafeLoader("")))
    except yamlfile._Unusual:
        return ("unusual",)


def _pyyaml(text: str):
    """PyYAML's pure-Python ``safe_load``: ("value", v) or ("error",).  Its scanner raises a
    bare ValueError (``chr()`` out of range) on a quoted ``\\U`` escape above U+10FFFF, where
    libyaml raises a ScannerError: both are a refusal of the text."""
    try:
        return ("value", yaml.safe_load(text))
    except (yaml.YAMLError, ValueError):
        return ("error",)


BLOCK = [
    "a: 1\nb:\n  - x\n  - y\nc: null\n", "a:\n- 1\n- 2\nb: 3\n", "- - a\n  - b\n- - c\n",
    "- a: 1\n  b: [1, 2]\n- {c: d}\n", "# head\na: 1  # one\n\n   \nb: 2\n", "a:\nb:\n", "a:\n  b:\n",
    "a: 'q q'\nb: \"x y\"\n", "a: [1.0, -2, 0.5, -0.0]\nb: [1.0e+5, 1.0e5, 1e5, .5, 01]\n",
    "a: [[1, 2], [3, 4]]\n", "1: a\nyes: b\n~: c\n2001-12-14: d\n", "a: 1\na: 2\n", "  a: 1\n  b: 2\n",
    "a: 1\n  b: 2\n", "a: b\n  c\n", "- a\n  b\n", "- a\n -b\n", "a:\n    b: 1\n  c: 2\n",
    "a: [1, 2\n", "a: [1, 2],\n", "a: [1], [2]\nb: [3]]\n", "a: [,]\n", "a: [1,]\n", "a: {b: 1, c: [2]}\n",
    "a: {b: 1,}\n", "a: b: c\n", "a:b\n", "-a: 1\n", "- -1\n- - 1\n", "a: -\n", "-\n- \n-  x\n", "x\n",
    "x\ny: 1\n", "a: 1\n---\nb: 2\n", "a: x---y\n", "a: ...\n", "%YAML 1.1\n--- a\n", "? a\n: b\n",
    "a: #c\n  b: 1\n", "a: x#y\n", "a: 'x # y'\n", "a: [on, off, null, ~, True]\n", "a: 0x1F\nb: 012\n",
    "a: [1.5, [2, 3]]\nb: [4]\n", "a:  \n  - 1\n", "a: b c  d\n", "a: [b c, d]\n", "- [a, 'b', \"c\"]\n",
    "a: .inf\nb: -.inf\nc: .nan\n", "a: 1_000\nb: 1:30\n", "a:\n- b: 1\n  c: 2\nd: 3\n", "a:\n- b\nc\n",
    "- a\n-\n  - b\n", "a: [1, 2] # c\n", "[1, 2]\n", "{a: 1}\n", "a: }\n", "a: ]\n", "a: [1 2]\n",
]


@pytest.mark.parametrize("text", BLOCK)
def test_the_line_reader_reads_as_pyyaml_or_leaves_the_text(text):
    """Never another value than PyYAML's: the same value, or the text left to the parser
    (which then gives PyYAML's value or error)."""
    got, ref = _lines_or_unusual(text), _pyyaml(text)
    assert got == ("unusual",) or (ref[0] == "value" and _same(got[1], ref[1])), (text, got, ref)
    try:
        final = ("value", load(text))
    except yaml.YAMLError:
        final = ("error",)
    assert final[0] == ref[0] and (ref[0] == "error" or _same(final[1], ref[1])), (text, final, ref)


def test_the_line_reader_reads_the_common_files_itself():
    """A scene as a user dumps it, the files offsetik ships: read without the parser."""
    from pathlib import Path

    scene = {"obstacles": [{"name": f"b{i}", "box": [0.1, 0.2, 0.3], "sphere": -0.0 if i else 1.0e-05,
                            "pose": {"xyz": [i, 0.5, -1.25], "rpy": [0, 0, 0.5]}} for i in range(30)]}
    texts = [yaml.safe_dump(scene, default_flow_style=style) for style in (None, False)]
    root = Path(__file__).resolve().parents[1]
    texts += [p.read_text() for p in sorted(root.glob("robots/**/*.yaml"))]
    assert len(texts) > 2
    for text in texts:
        got = _lines_or_unusual(text)
        assert got != ("unusual",), text[:200]
        assert _same(got[1], yaml.safe_load(text))


_EDITS = st.sampled_from([" ", "  ", "-", "- ", ":", ": ", "#", " #", "[", "]", "{", "}", ",", "\n",
                          "'", '"', "---", "~", "1", ".5", "e+5", "x"])


@settings(max_examples=400, deadline=None, derandomize=True, database=None)
@given(doc=documents, style=st.sampled_from([None, False]), data=st.data())
def test_an_edited_document_is_read_as_pyyaml_reads_it_or_left_to_it(doc, style, data):
    """Random edits of a dumped document (broken indentation, stray indicators, comments):
    the line reader gives PyYAML's value or leaves the text, never another value."""
    text = yaml.safe_dump(doc, default_flow_style=style)
    for _ in range(data.draw(st.integers(1, 3))):
        at = data.draw(st.integers(0, len(text)))
        text = text[:at] + data.draw(_EDITS) + text[at:]
    got, ref = _lines_or_unusual(text), _pyyaml(text)
    assert got == ("unusual",) or (ref[0] == "value" and _same(got[1], ref[1])), (text, got, ref)


def test_the_collector_is_paused_only_while_a_file_is_read():
    """gc_paused restores the collector as it was, after a document and after a refusal."""
    import gc

    assert gc.isenabled()
    assert load("a: [1, 2]\n") == {"a": [1, 2]} and gc.isenabled()
    with pytest.raises(Refused):
        load(_bomb(12))
    assert gc.isenabled()
    gc.disable()
    try:
        load("a: 1\n")
        assert not gc.isenabled()  # left off by whoever turned it off
    finally:
        gc.enable()


@pytest.mark.parametrize("pure", [False, True])
def test_an_escape_beyond_unicode_is_a_yaml_error_with_either_loader(monkeypatch, tmp_path, pure):
    """``"\\U00110000"`` is not a character: libyaml says so with a ScannerError, PyYAML's
    pure-Python scanner with a bare ValueError from ``chr()``; load raises a YAMLError for
    both, and a scene file with it is a SceneError."""
    from offsetik.errors import SceneError
    from offsetik.scene import Scene

    if pure:
        monkeypatch.delattr(yaml, "CSafeLoader", raising=False)
    text = 'obstacles:\n  - {box: [1, 1, 1], name: "\\U00110000"}\n'
    with pytest.raises(yaml.YAMLError, match="[Uu]nicode"):
        load(text)
    with pytest.raises(SceneError, match="cannot parse"):
        path = tmp_path / "scene.yaml"
        path.write_text(text)
        Scene.load(path)
