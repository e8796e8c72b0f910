"""YAML documents read with a bound on alias expansion, fast.

Every YAML file offsetik reads (scene files, DH tables, joint-limit files) goes through
:func:`load`.  A YAML alias (``*name``) repeats the node its anchor names; nested aliases
make a few hundred bytes stand for billions of nodes (an alias "bomb") that PyYAML would
build until the memory runs out.  :func:`load` counts the nodes that aliases repeat as the
document is read and refuses the file as soon as they pass the caller's bound, before
anything big is built; an alias inside the node it names (a recursive structure) is
refused too.

The document is built from the C parser's events (``yaml.CSafeLoader``, in PyYAML's wheels)
by the loop below rather than by PyYAML's node graph and its Python constructor, which
cost about 25 µs a node (4-5 s for a 10,000-obstacle scene); each scalar is resolved by
PyYAML's own implicit-resolver table and, where it is not a plain decimal number, built by
PyYAML's own constructor, so the values are PyYAML's ``safe_load``'s.  A document with
what the loop does not handle (explicit tags, merge keys ``<<``, complex keys, several
documents, a duplicate or undefined anchor) is read by PyYAML's composer and constructor
instead, with the same bound measured on the node graph first.

Before either, the common file — block mappings and sequences, one line per entry, leaves
written plain, quoted without escapes or as one-line flow collections, comments — is read
line by line (:func:`_from_lines`, 2-3× faster than the event loop: the C parser makes a
Python object per event).  Anything else (anchors and aliases, tags, multi-line scalars,
block scalars, document markers, tabs, a character it does not know) sends the text to the
event loop, so the bound on aliases is kept; the scalars are resolved by the same
PyYAML-table function as in the event loop.
"""

from __future__ import annotations

import gc
import re
from contextlib import contextmanager

__all__ = ["gc_paused", "load"]

#: A plain scalar that PyYAML's resolver makes a float and ``float()`` reads the same.
_PLAIN_FLOAT = re.compile(r"[-+]?[0-9]+\.[0-9]*(?:[eE][-+][0-9]+)?\Z")
#: ... an int that ``int()`` reads the same (no octal, hex, underscores, sexagesimal).
_PLAIN_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]*)\Z")
_TAG = "tag:yaml.org,2002:"


@contextmanager
def gc_paused():
    """Python's cyclic garbage collector paused for the block (restored as it was).

    Building a scene file's hundreds of thousands of small objects (its lists and dicts, the
    obstacles, their collision objects) triggers a full collection again and again, each
    walking every object alive: about a third of the time of a 10,000-obstacle scene.  What is
    built there holds no reference cycle, so nothing is left for the collector to find."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


class _Unusual(Exception):
    """The event loop met something it leaves to PyYAML's composer and constructor."""


def load(text: str, *, max_alias_nodes: int, error,
         limit_name: str = "offsetik.config.SCENE_MAX_ALIAS_NODES"):
    """The one YAML document of ``text`` (None for an empty stream).

    Parameters
    ----------
    text : str
    max_alias_nodes : int
        The most nodes that aliases may repeat beyond the document's own.
    error : callable(str) -> Exception
        Makes the caller's named error from a message (a refused alias expansion or a
        recursive alias); the caller adds the file's name.
    limit_name : str
        Where the bound is set, for the message.

    Raises
    ------
    yaml.YAMLError
        The text is not YAML (PyYAML's message).
    Exception
        ``error(message)``: aliases repeat more than ``max_alias_nodes`` nodes, or one refers
        to a node that contains it.
    """
    import yaml

    def too_many(repeated: int, distinct: int, partial: bool = False):
        return error(f"its YAML aliases repeat {'more than ' if partial else ''}{repeated} nodes "
                     f"(the document has {distinct}{' before them' if partial else ''}), more "
                     f"than the {max_alias_nodes} a file may ({limit_name}): write the values out")

    fast = getattr(yaml, "CSafeLoader", None)
    with gc_paused():
        try:
            return _from_lines(text, (fast or yaml.SafeLoader)(""))
        except _Unusual:
            pass
        if fast is not None:
            try:
                return _from_events(fast(text), max_alias_nodes, error, too_many)
            except _Unusual:
                pass
    return _from_nodes((fast or yaml.SafeLoader)(text), max_alias_nodes, error, too_many)


def _recursive(error):
    return error("a YAML alias refers to a node that contains it (a recursive structure): refused")


def _scalars(loader):
    """(cache, scalar): ``scalar(text)`` builds a plain scalar's value as PyYAML's safe loader
    does and keeps it in ``cache`` (text -> value: keys and repeated numbers are read once;
    every value it holds is immutable)."""
    from yaml.nodes import ScalarNode

    table = loader.yaml_implicit_resolvers
    wildcard = table.get(None, [])
    bools = loader.bool_values
    build = {_TAG + "int": loader.construct_yaml_int, _TAG + "float": loader.construct_yaml_float,
             _TAG + "timestamp": loader.construct_yaml_timestamp}
    cache: dict = {}

    def scalar(value: str):
        if _PLAIN_FLOAT.match(value):
            out = float(value)
        elif _PLAIN_INT.match(value):
            out = int(value)
        else:
            tag = _TAG + "str"
            for t, regexp in table.get(value[:1], []) + wildcard:
                if regexp.match(value):
                    tag = t
                    break
            if tag in build:
                out = build[tag](ScalarNode(tag, value))
            elif tag == _TAG + "str":
                out = value
            elif tag == _TAG + "null":
                out = None
            elif tag == _TAG + "bool":
                out = bools[value.lower()]
            else:  # merge keys (<<) and the like: PyYAML's own rules
                raise _Unusual(tag)
        cache[value] = out
        return out

    return cache, scalar


def _from_events(loader, limit: int, error, too_many):
    """The document built from the parser's events, aliases counted as they come.

    ``nodes`` counts the nodes of the document with every alias expanded, as they come;
    an anchored node stands for the count between its start and its end, and an alias adds
    that many."""
    from yaml import events as E

    scalar_event, alias_event, end_events = E.ScalarEvent, E.AliasEvent, (E.SequenceEndEvent,
                                                                          E.MappingEndEvent)
    starts = {E.SequenceStartEvent: False, E.MappingStartEvent: True}
    try:
        cache, scalar = _scalars(loader)
        cached = cache.get
        get = loader.get_event
        get()  # the stream's start
        if isinstance(get(), E.StreamEndEvent):
            return None
        anchors: dict = {}  # anchor -> (value, nodes it stands for)
        opened: set = set()  # anchors of the collections being read
        stack: list = []  # the enclosing collections: (container, is_mapping, key, anchor, start)
        cur, is_map, key = None, False, _NO_KEY
        nodes = distinct = 0
        root = None
        while True:
            ev = get()
            kind = type(ev)
            if kind is scalar_event:
                if ev.tag is not None and ev.tag != "!":
                    raise _Unusual("tag")
                value = ev.value
                if ev.implicit[0]:  # plain: resolved (a quoted scalar is the string)
                    text, value = value, cached(value, _NO_KEY)
                    if value is _NO_KEY:
                        value = scalar(text)
                nodes += 1
                distinct += 1
                if ev.anchor is not None:
                    if ev.anchor in anchors or ev.anchor in opened:
                        raise _Unusual("duplicate anchor")
                    anchors[ev.anchor] = (value, 1)
            elif kind is alias_event:
                if ev.anchor in opened:
                    raise _recursive(error)
                if ev.anchor not in anchors:
                    raise _Unusual("undefined alias")
                value, size = anchors[ev.anchor]
                nodes += size
                if nodes - distinct > limit:
                    raise too_many(limit, distinct, partial=True)
            elif kind in starts:
                if ev.tag is not None and ev.tag != "!":
                    raise _Unusual("tag")
                anchor = ev.anchor
                if anchor is not None:
                    if anchor in anchors or anchor in opened:
                        raise _Unusual("duplicate anchor")
                    opened.add(anchor)
                stack.append((cur, is_map, key, anchor, nodes))
                is_map = starts[kind]
                cur, key = ({} if is_map else []), _NO_KEY
                nodes += 1
                distinct += 1
                continue
            elif kind in end_events:
                value = cur
                cur, is_map, key, anchor, start = stack.pop()
                if anchor is not None:
                    opened.discard(anchor)
                    anchors[anchor] = (value, nodes - start)
            elif kind is E.DocumentEndEvent:
                break
            else:
                raise _Unusual(kind.__name__)
            if not is_map:
                if cur is None:
                    root = value
                else:
                    cur.append(value)
            elif key is _NO_KEY:
                if isinstance(value, (list, dict)):
                    raise _Unusual("complex key")
                key = value
            else:
                cur[key] = value
                key = _NO_KEY
        if not isinstance(get(), E.StreamEndEvent):
            raise _Unusual("several documents")
        return root
    finally:
        loader.dispose()


_NO_KEY = object()

def _from_nodes(loader, limit: int, error, too_many):
    """PyYAML's composer and constructor, the node graph measured before anything is built
    (aliases share their node: the graph is small even when its expansion is not)."""
    import yaml

    try:
        try:
            node = loader.get_single_node()
        except ValueError as exc:  # the pure-Python scanner's chr() of a \U escape > U+10FFFF
            raise yaml.YAMLError(f"found an invalid Unicode character escape ({exc})") from None
        if node is None:
            return None
        expanded, distinct = _node_counts(node, error)
        if expanded - distinct > limit:
            raise too_many(expanded - distinct, distinct)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _node_counts(root, error) -> tuple[int, int]:
    """(nodes once every alias is expanded, distinct nodes) of a YAML node graph; ``error``
    for an alias that contains itself.  Iterative, each node visited once."""
    import yaml

    def children(node):
        if isinstance(node, yaml.SequenceNode):
            return node.value
        if isinstance(node, yaml.MappingNode):
            return [x for pair in node.value for x in pair]
        return ()

    size: dict = {}
    open_: set = set()
    stack = [(root, False)]
    while stack:
        node, leaving = stack.pop()
        key = id(node)
        if leaving:
            open_.discard(key)
            size[key] = 1 + sum(size[id(c)] for c in children(node))
            continue
        if key in size:
            continue
        open_.add(key)
        stack.append((node, True))
        for c in children(node):
            if id(c) in open_:
                raise _recursive(error)
            if id(c) not in size:
                stack.append((c, False))
    return size[id(root)], len(size)


# ------------------------------------------------------------------------- the line reader
#: A plain scalar of the line reader: none of YAML's indicators, no ':' or '#', not "- ".
_PLAIN = r"(?!-(?: |$))[A-Za-z0-9_.+\-/~](?:[A-Za-z0-9_.+\-/~ ]*[A-Za-z0-9_.+\-/~])?"
#: A line: its indent, its "- " markers, a key (a plain scalar before ": " or a final ":"),
#: the rest (document markers and directives are refused before).
_KEY = r"[A-Za-z0-9_.+/~](?:[A-Za-z0-9_.+\-/~ ]*[A-Za-z0-9_.+\-/~])?"
_LINES = re.compile(rf"^( *)((?:-(?: +|$))*)(?:({_KEY}):(?: +|$))?((?:.*\S)?) *$", re.MULTILINE)
_PLAIN_RE = re.compile(rf"{_PLAIN}\Z")
#: One token of a one-line flow collection: an indicator, ": ", a quoted or plain scalar.
_FLOW = re.compile(r" *(?:([\[\]{},])|(:)(?= )|'([^']*)'|\"([^\"\\]*)\"|"
                   rf"({_PLAIN}))")
#: A number that JSON and PyYAML's resolver read as the same int or float.
_NUMBER = r"-?(?:0|[1-9][0-9]*)(?:\.[0-9]+(?:[eE][-+][0-9]+)?)?"
_NUMBERS = re.compile(rf"\[(?:{_NUMBER}(?:, {_NUMBER})*)?\]\Z")
#: A character outside the numbers JSON and PyYAML's resolver read alike without an exponent
#: (ints and decimal fractions: digits, '.', '-'), besides the flow sequences' own.
_NOT_JSON_SAFE = re.compile(r"[^0-9.\-, \[\]]")
_QUOTED = re.compile(r"'([^']*)'\Z|\"([^\"\\]*)\"\Z")
_MAX_DEPTH = 100


def _from_lines(text: str, loader):
    """The document of ``text`` read line by line, or :class:`_Unusual` for what this reader
    leaves to the event loop.

    A line is an indent, "- " markers, a key with what follows its colon, or a value alone;
    each marker and key is an entry at its column.  Entries at one column are the items of
    one block collection (a sequence's markers, a mapping's keys); an entry deeper than a
    marker or key without a value opens that value (a mapping's sequence may also stand at
    the key's own column, as YAML allows); a shallower one closes the collections deeper
    than it.  One pass, the containers built as the lines come."""
    try:
        cache, scalar = _scalars(loader)
    finally:
        loader.dispose()
    if "\t" in text or "\r" in text or "&" in text or "*" in text or "!" in text or "|" in text \
            or ">" in text or "\\" in text or "---" in text or "..." in text or "%" in text:
        raise _Unusual("characters the line reader leaves to the parser")
    from json import loads

    cached = cache.get
    if "#" in text:
        lines = [_line(line) for line in text.split("\n")]
    else:
        lines = _LINES.findall(text)
        if len(lines) != text.count("\n") + 1:  # a line it does not match: a marker, a directive
            raise _Unusual("line")

    def leaf(rest: str):
        value = cached(rest, _NO_KEY)
        if value is not _NO_KEY:
            return value
        if _PLAIN_RE.match(rest):
            return scalar(rest)
        c = rest[0]
        if c == "[" and _NUMBERS.match(rest):  # numbers JSON and PyYAML read alike: read by C
            return loads(rest)
        if c in "[{":
            return flow(rest)
        q = _QUOTED.match(rest)
        if q is None:
            raise _Unusual("scalar")
        return q.group(1) if q.group(1) is not None else q.group(2)

    def flow(rest: str):
        tokens, pos, n = [], 0, len(rest)
        while pos < n:
            t = _FLOW.match(rest, pos)
            if t is None or t.end() == pos:
                raise _Unusual("flow")
            pos = t.end()
            ind, colon, single, double, plain = t.groups()
            if ind is not None or colon is not None:
                tokens.append(ind or ":")
            else:
                value = (single if single is not None else double if double is not None
                         else scalar(plain) if cached(plain, _NO_KEY) is _NO_KEY else cache[plain])
                tokens.append((value,))
        value, i = flow_node(tokens, 0, 0)
        if i != len(tokens):
            raise _Unusual("flow")
        return value

    def flow_node(tokens, i, depth):
        if i >= len(tokens) or depth > _MAX_DEPTH:
            raise _Unusual("flow")
        t = tokens[i]
        if type(t) is tuple:
            return t[0], i + 1
        if t not in "[{":
            raise _Unusual("flow")
        close = "]" if t == "[" else "}"
        out: list | dict = [] if t == "[" else {}
        i += 1
        if i < len(tokens) and tokens[i] == close:
            return out, i + 1
        while True:
            value, i = flow_node(tokens, i, depth + 1)
            if close == "}":
                if type(value) in (list, dict) or i >= len(tokens) or tokens[i] != ":":
                    raise _Unusual("flow mapping")
                out[value], i = flow_node(tokens, i + 1, depth + 1)
            else:
                out.append(value)
            if i < len(tokens) and tokens[i] == ",":
                i += 1
            elif i < len(tokens) and tokens[i] == close:
                return out, i + 1
            else:
                raise _Unusual("flow")

    # frames: [column, container, is a mapping, a sequence at its mapping's column]
    stack: list = []
    top: list = [-2, None, None, False]
    root = _NO_KEY
    slot = None  # (column, container, index or key) of a marker or key waiting for its value
    floor = -1  # after a value written on its line: no entry deeper than its key or marker
    numbers: list = []  # (container, index or key, text): the lists of numbers, read at the end
    later = numbers.append

    def put(box, k, rest: str) -> None:
        if rest[0] == "[":  # checked all at once at the end
            later((box, k, rest))
            box[k] = None
        else:
            box[k] = leaf(rest)

    for indent, dashes, key, rest in lines:
        if not (dashes or key or rest):
            if indent:
                raise _Unusual("line")
            continue  # a blank line
        col = len(indent)
        if key and not dashes and slot is None and top[0] == col and top[2] is True:
            box = top[1]  # the next key of the innermost mapping: the common line, directly
            k = cached(key, _NO_KEY)
            if k is _NO_KEY:
                k = scalar(key)
            if not rest:
                box[k] = None
                slot = (col, box, k)
            elif rest[0] == "[":
                later((box, k, rest))
                box[k] = None
            else:
                box[k] = leaf(rest)
            floor = col if rest else -1
            continue
        if dashes:
            entries = [(col + i, True) for i, c in enumerate(dashes) if c == "-"]
            col += len(dashes)
            entries.append((col, False if key else None if rest else _NO_KEY))
        else:
            entries = ((col, False if key else None),)
        for c, dash in entries:
            if dash is _NO_KEY:
                break  # markers alone
            if slot is not None and (c > slot[0] or (c == slot[0] and dash and type(slot[1]) is dict)):
                if dash is None:  # the value alone, on the next line
                    put(slot[1], slot[2], rest)
                    floor, slot = slot[0], None
                    continue
                box: list | dict = [] if dash else {}
                slot[1][slot[2]] = box
                top = [c, box, not dash, c == slot[0]]
                stack.append(top)
                slot = None
            elif root is _NO_KEY:
                if dash is None:
                    root = leaf(rest)
                    top = [-1, None, None, False]  # nothing may follow
                    stack.append(top)
                    continue
                root = [] if dash else {}
                top = [c, root, not dash, False]
                stack.append(top)
            elif top[0] == c and top[2] is not dash and dash is not None and not (floor >= 0 and c > floor):
                slot = None  # the next item of the innermost collection: the common case
            else:
                slot = None
                if c > floor >= 0 or c > top[0] or dash is None:
                    raise _Unusual("indentation")
                while stack and (stack[-1][0] > c or (stack[-1][3] and not dash and stack[-1][0] == c)):
                    stack.pop()
                if not stack or stack[-1][0] != c or stack[-1][2] is dash:
                    raise _Unusual("indentation")
                top = stack[-1]
            floor = -1
            box = top[1]
            if dash:
                box.append(None)
                slot = (c, box, len(box) - 1)
            else:
                k = cached(key, _NO_KEY)
                if k is _NO_KEY:
                    k = scalar(key)
                if rest:
                    put(box, k, rest)
                    floor = c
                else:
                    box[k] = None
                    slot = (c, box, k)
    if numbers:  # flow sequences: those of numbers JSON reads as PyYAML does, read by C at once
        joined = ",".join([t for _, _, t in numbers])
        values = None
        # flat lists of digits, '.', '-' (JSON numbers are then PyYAML's), one per leaf
        if not _NOT_JSON_SAFE.search(joined) and joined.count("[") == len(numbers) \
                and all(t.count("]") == 1 and t[-1] == "]" for _, _, t in numbers):
            try:
                values = loads(f"[{joined}]")
            except ValueError:
                pass
        if values is None or len(values) != len(numbers):
            values = [loads(t) if _NUMBERS.match(t) else flow(t) for _, _, t in numbers]
        for (box, k, _), value in zip(numbers, values):
            box[k] = value
    return None if root is _NO_KEY else root


def _line(line: str) -> tuple:
    """(indent, markers, key, rest) of one line with a comment, as ``_LINES`` finds them."""
    k = line.find("#")
    if k >= 0:
        if not line[:k] or line[:k].isspace():
            return ("", "", "", "")  # a comment line
        if "'" in line or '"' in line or line[k - 1] != " ":
            raise _Unusual("comment")
        line = line[:k]
        if not line or line.isspace():
            return ("", "", "", "")
    m = _LINES.match(line)
    if m is None or m.end() != len(line):
        raise _Unusual("line")
    return m.groups("")
