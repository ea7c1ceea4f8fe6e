"""Reading YAML files bounded in time and memory, with the line of every key and every problem located.

What the scenario, sweep and comparison files share (:mod:`orchestrator.core.schema`,
:mod:`orchestrator.analyses.grid_sweep`, :mod:`orchestrator.analyses.comparison`):

- :func:`read_yaml` reads a file with PyYAML's safe loader only: UTF-8 text of at most
  :data:`MAX_FILE_BYTES`, nested at most :data:`MAX_DEPTH` deep and, with its YAML aliases
  expanded, at most :data:`MAX_NODES` values (an "alias bomb" is refused before it is built);
  duplicate keys are problems with their line. :func:`parse_yaml` does the same for text.
- Mappings and lists it returns remember the line of each key and item: :func:`line_of`.
- :func:`unknown_keys` reports the keys a mapping must not have, with the valid ones and a guess.
"""

from __future__ import annotations

import difflib
import os
import stat
from pathlib import Path

import yaml

from .errors import Location, Problem, ScenarioError

MAX_FILE_BYTES = 1 << 20
MAX_DEPTH = 64
MAX_NODES = 100_000


class _Mapping(dict):
    """A dict that remembers the line of each key."""

    lines: dict


class _Sequence(list):
    """A list that remembers the line of each item."""

    lines: list


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """PyYAML's safe loader, keeping line numbers and noting duplicate keys with their path."""

    duplicates: list
    path: list
    failed_at: str = ""
    """The key path of a value its tag could not take."""


def _construct(loader: _Loader, node: yaml.Node):
    """``node``'s value; a value its tag cannot take (``!!float 100 lb``, ``!!int 4.5``) is a YAML
    error at the node's line, not a Python exception."""
    try:
        return loader.construct_object(node, deep=True)
    except yaml.YAMLError:
        loader.failed_at = loader.failed_at or ".".join(loader.path).replace(".[", "[")
        raise
    except (ValueError, TypeError, OverflowError, ArithmeticError, AttributeError, LookupError):
        tag = node.tag.replace("tag:yaml.org,2002:", "!!")
        shown = node.value if isinstance(node, yaml.ScalarNode) else "this value"
        loader.failed_at = ".".join(loader.path).replace(".[", "[")
        raise yaml.constructor.ConstructorError(None, None, f"{shown!r} is not a value of the tag {tag}; write "
                                                            f"the value without the tag",
                                                node.start_mark) from None


def _expect(loader: _Loader, node: yaml.Node, kind: type, what: str) -> None:
    """Refuse a node of another kind under a collection's tag (``!!seq 5``), at its line."""
    if not isinstance(node, kind):
        loader.failed_at = ".".join(loader.path).replace(".[", "[")
        raise yaml.constructor.ConstructorError(None, None, f"the tag {node.tag.replace('tag:yaml.org,2002:', '!!')} "
                                                            f"needs {what}; write the value without the tag",
                                                node.start_mark)


def _mapping(loader: _Loader, node: yaml.MappingNode) -> _Mapping:
    _expect(loader, node, yaml.MappingNode, "a mapping")
    loader.flatten_mapping(node)
    result = _Mapping()
    result.lines = {}
    for key_node, value_node in node.value:
        key = _construct(loader, key_node)
        if isinstance(key, (dict, list)):
            raise yaml.constructor.ConstructorError(None, None, "a mapping key must be a plain value",
                                                    key_node.start_mark)
        if key in result:
            loader.duplicates.append((".".join(loader.path + [str(key)]), key, key_node.start_mark.line + 1))
        loader.path.append(str(key))
        result[key] = _construct(loader, value_node)
        loader.path.pop()
        result.lines[key] = key_node.start_mark.line + 1
    return result


def _sequence(loader: _Loader, node: yaml.SequenceNode) -> _Sequence:
    _expect(loader, node, yaml.SequenceNode, "a list")
    result = _Sequence()
    for i, item in enumerate(node.value):
        loader.path.append(f"[{i}]")
        result.append(_construct(loader, item))
        loader.path.pop()
    result.lines = [item.start_mark.line + 1 for item in node.value]
    return result


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _sequence)



def suggest(word: str, choices: list[str] | tuple[str, ...]) -> str:
    """A guess at what a misspelt name meant, to append to a message.

    Parameters
    ----------
    word : str
        The name as written (any value; compared as text).
    choices : list or tuple of str
        The valid names.

    Returns
    -------
    str
        ``" (did you mean 'x'?)"`` for a close match among ``choices``, else ``""``.
    """
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def choices_text(choices) -> str:
    """The valid choices for a message.

    Parameters
    ----------
    choices : iterable
        Names, or a mapping whose keys are the names; each is shown with ``str``.

    Returns
    -------
    str
        ``"A, B, T"``, or ``"none"`` if there are none.
    """
    return ", ".join(str(c) for c in choices) if choices else "none"


def read_text(path: Path, what: str, limit: int = MAX_FILE_BYTES) -> str:
    """The text of ``path``: UTF-8 (a byte-order mark allowed), at most ``limit`` bytes.

    Parameters
    ----------
    path : Path
        The file.
    what : str
        What the file is (``"scenario"``), for the messages.
    limit : int, optional
        Its largest size in bytes (a measured record's is larger than :data:`MAX_FILE_BYTES`).

    Returns
    -------
    str
        The text, without a byte-order mark.

    Raises
    ------
    ScenarioError
        Saying what is wrong, and where: the file cannot be read, is too large, is UTF-16 or
        UTF-32, or is not UTF-8 (with the line of the first byte that is not).
    """
    source = str(path)
    try:
        # Opened without blocking and checked before it is read: a FIFO or a device would hang or never end.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with open(fd, "rb", closefd=True) as f:
            kind = _kind(os.fstat(f.fileno()).st_mode)
            if kind:
                raise ScenarioError([Problem(Location(source, None, ""), f"is {kind}, not a file; give the {what} "
                                                                         f"file itself")])
            data = f.read(limit + 1)
    except OSError as e:
        raise ScenarioError([Problem(Location(source, None, ""), f"cannot read the {what}: {e.strerror or e}")]) \
            from None
    if len(data) > limit:
        size = Path(path).stat().st_size if Path(path).is_file() else len(data)
        raise ScenarioError([Problem(Location(source, None, ""),
                                     f"the {what} is {size / 2**20:.1f} MiB; a {what} is at most "
                                     f"{limit // 1024} kiB of text")])
    for bom, name in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"), (b"\xff\xfe", "UTF-16"),
                      (b"\xfe\xff", "UTF-16")):
        if data.startswith(bom):
            raise ScenarioError([Problem(Location(source, 1, ""), f"the {what} is {name} text; save it as UTF-8")])
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise ScenarioError([Problem(Location(source, line, ""),
                                     f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}); save the "
                                     f"{what} as UTF-8")]) from None


def _kind(mode: int) -> str:
    """What a file of ``mode`` is, if it is not a regular file (``"a FIFO"``), else ``""``."""
    for test, kind in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "" if stat.S_ISREG(mode) else "not a regular file"


def _check_size(text: str, source: str) -> None:
    """Refuse, before anything is built, YAML nested deeper than :data:`MAX_DEPTH` or that
    expands through aliases to more than :data:`MAX_NODES` values (one pass over the events)."""
    depth, anchors = 0, {}
    counts = [0]  # values in each open collection, expanded
    opened: list[str | None] = []
    try:
        for event in yaml.parse(text, Loader=_Loader):
            if isinstance(event, yaml.AliasEvent):
                counts[-1] += anchors.get(event.anchor, 1)
            elif isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_DEPTH:
                    raise ScenarioError([Problem(Location(source, event.start_mark.line + 1, ""),
                                                 f"nested more than {MAX_DEPTH} levels deep")])
                counts.append(1)
                opened.append(event.anchor)
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
                size = counts.pop()
                anchor = opened.pop()
                if anchor is not None:
                    anchors[anchor] = size
                counts[-1] += size
            elif isinstance(event, yaml.ScalarEvent):
                counts[-1] += 1
                if event.anchor is not None:
                    anchors[event.anchor] = 1
            if counts[-1] > MAX_NODES or sum(counts) > MAX_NODES:
                line = event.start_mark.line + 1 if event.start_mark is not None else None
                raise ScenarioError([Problem(Location(source, line, ""),
                                             f"more than {MAX_NODES} values with its YAML aliases expanded; a "
                                             f"scenario is a few hundred")])
    except yaml.YAMLError:
        return  # the loader says what is wrong, with its line


def _yaml_problem(e: yaml.YAMLError, text: str, source: str) -> tuple[Location, str]:
    """Where in ``text`` PyYAML's error is, and what it says, on one line."""
    mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
    if mark is not None:
        line = mark.line + 1
    elif isinstance(getattr(e, "position", None), int):  # a character YAML does not accept
        line = text[:e.position].count("\n") + 1
    else:
        line = None
    if isinstance(e, yaml.reader.ReaderError):
        character = chr(e.character) if isinstance(e.character, int) else e.character
        what_wrong = f"the character {character!r} is not allowed in YAML ({e.reason})"
    else:
        what_wrong = getattr(e, "problem", None) or str(e)
    return Location(source, line, ""), "not valid YAML: " + " ".join(str(what_wrong).split())


def read_yaml(path: Path, what: str) -> tuple[object, list[Problem], str]:
    """Parse the file ``path`` safely, keeping line numbers.

    Parameters
    ----------
    path : Path
        The file.
    what : str
        What the file is (``"scenario"``, ``"sweep"``), for the messages.

    Returns
    -------
    data : object
        The YAML's value; its mappings and lists remember their lines (:func:`line_of`).
    problems : list of Problem
        The duplicate keys, each with its line.
    text : str
        The file's text.

    Raises
    ------
    ScenarioError
        If the file cannot be read, is too large, or is not YAML.
    """
    text = read_text(path, what)
    data, problems = parse_yaml(text, str(path))
    return data, problems, text


def parse_yaml(text: str, source: str) -> tuple[object, list[Problem]]:
    """Parse YAML ``text`` as :func:`read_yaml` parses a file's.

    Parameters
    ----------
    text : str
        The YAML.
    source : str
        What names it in the messages (a file name, ``"<scenario>"``).

    Returns
    -------
    data : object
        The YAML's value; its mappings and lists remember their lines (:func:`line_of`).
    problems : list of Problem
        The duplicate keys, each with its line and key path.

    Raises
    ------
    ScenarioError
        If ``text`` is not YAML, is nested too deep or expands to too many values.
    """
    _check_size(text, source)
    loader = _Loader(text)
    loader.duplicates = []
    loader.path = []
    try:
        node = loader.get_single_node()
        data = _construct(loader, node) if node is not None else None
    except yaml.YAMLError as e:
        where, message = _yaml_problem(e, text, source)
        raise ScenarioError([Problem(Location(where.source, where.line, loader.failed_at), message)]) from None
    finally:
        loader.dispose()
    problems = [Problem(Location(source, line, key_path.replace(".[", "[")), f"the key {key!r} appears more than once")
                for key_path, key, line in loader.duplicates]
    return data, problems


def line_of(container, key) -> int | None:
    """The line of ``key`` in a mapping (or of item ``key`` in a list) that :func:`read_yaml` made.

    Parameters
    ----------
    container : dict or list
        A mapping or list from :func:`read_yaml` or :func:`parse_yaml`, or any other.
    key : object
        A key of the mapping, or an index into the list.

    Returns
    -------
    int or None
        The 1-based line; None for any other container (a mapping built in Python) or a key it
        does not have.
    """
    lines = getattr(container, "lines", None)
    if isinstance(lines, dict):
        return lines.get(key)
    if isinstance(lines, list) and isinstance(key, int) and 0 <= key < len(lines):
        return lines[key]
    return None


def unknown_keys(mapping: dict, valid, source: str, prefix: str = "") -> list[Problem]:
    """A problem for each key of ``mapping`` not in ``valid``, with a guess and the valid keys.

    Parameters
    ----------
    mapping : dict
        The mapping as read (its keys' lines are used where it has them).
    valid : sequence of str
        The keys it may have.
    source : str
        The file name, for the locations.
    prefix : str, optional
        The mapping's key path (``"components.valve."``).

    Returns
    -------
    list of Problem
        Empty if every key is valid.
    """
    return [Problem(Location(source, line_of(mapping, key), f"{prefix}{key}"),
                    f"unknown key{suggest(key, valid)}; valid keys: {choices_text(valid)}")
            for key in mapping if key not in valid]
