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
"""

from __future__ import annotations

import re

__all__ = ["load"]

#: A plain scalar that PyYAML's resolver makes a float and ``float()`` reads the same.
_PLAIN_FLOAT = re.compile(r"[-+]?[0-9]+\.[0-9]*(?:[eE][-+][0-9]+)?\Z")
#: ... an int that ``int()`` reads the same (no octal, hex, underscores, sexagesimal).
_PLAIN_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]*)\Z")
_TAG = "tag:yaml.org,2002:"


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
    try:
        node = loader.get_single_node()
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
