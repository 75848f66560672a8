"""YAML that remembers where each key was written, for the files users edit (servo configs,
mood files), so that an error names the file, the line and the key.

:func:`read_yaml` parses with PyYAML's safe loader and returns plain Python values whose
mappings and lists are :class:`YamlMap` / :class:`YamlList`: a ``dict`` / ``list`` that also
carry the 1-based line of each key or item.  A key given twice is refused (YAML would keep
the last one silently); merge keys (``<<: *anchor``) are honoured.  :func:`key_lines` turns
a tree into ``{"support.shin.x[2]": line}`` for messages that name a key by its path.
"""

from __future__ import annotations

import difflib
from typing import Any, Iterable

import yaml

from biped.errors import InputError

__all__ = ["YamlMap", "YamlList", "read_yaml", "key_lines", "did_you_mean"]


class YamlMap(dict):
    """A YAML mapping; ``line`` of the mapping, ``lines[key]`` of each key (1-based)."""

    line: int
    lines: dict


class YamlList(list):
    """A YAML list; ``line`` of the list, ``lines[i]`` of each item (1-based)."""

    line: int
    lines: list


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _build(node: yaml.Node, loader: yaml.SafeLoader, file: str, path: str,
           error: type[InputError]) -> Any:
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)  # merge keys (<<: *anchor)
        out = YamlMap()
        out.line, out.lines = node.start_mark.line + 1, {}
        for knode, vnode in node.value:
            key = loader.construct_object(knode, deep=True) if isinstance(
                knode, yaml.ScalarNode) else None
            kline = knode.start_mark.line + 1
            if not isinstance(key, (str, int, float)) or isinstance(key, bool):
                raise error("a key must be a plain name", file=file, line=kline,
                            key=path or None)
            key = str(key)
            if key in out:
                raise error(f"duplicate key (first on line {out.lines[key]}); valid: each key "
                            "once", file=file, line=kline, key=_join(path, key))
            out[key] = _build(vnode, loader, file, _join(path, key), error)
            out.lines[key] = kline
        return out
    if isinstance(node, yaml.SequenceNode):
        out = YamlList(_build(v, loader, file, f"{path}[{i}]", error)
                       for i, v in enumerate(node.value))
        out.line, out.lines = node.start_mark.line + 1, [v.start_mark.line + 1 for v in node.value]
        return out
    return loader.construct_object(node, deep=True)


def read_yaml(text: str, *, file: str, error: type[InputError] = InputError) -> Any:
    """The document in ``text``: scalars, :class:`YamlMap` and :class:`YamlList`; None for an
    empty document.  Malformed YAML, a key given twice or a key that is not a plain name
    raise ``error`` (an :class:`~biped.errors.InputError` class) naming ``file`` and the
    line."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        return None if node is None else _build(node, loader, file, "", error)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise error(f"malformed YAML: {problem}; valid: YAML mapping syntax",
                    file=file, line=None if mark is None else mark.line + 1) from None
    finally:
        loader.dispose()


def key_lines(tree: Any, path: str = "") -> dict[str, int]:
    """``{key path: line}`` for every key and list item under ``tree``: ``a.b`` for a key,
    ``a.b[2]`` for an item."""
    out: dict[str, int] = {}
    if isinstance(tree, YamlMap):
        for key, value in tree.items():
            p = _join(path, key)
            out[p] = tree.lines[key]
            out.update(key_lines(value, p))
    elif isinstance(tree, YamlList):
        for i, value in enumerate(tree):
            p = f"{path}[{i}]"
            out[p] = tree.lines[i]
            out.update(key_lines(value, p))
    return out


def did_you_mean(name: Any, valid: Iterable[str]) -> str:
    """``"did you mean 'x'? "`` for the valid name nearest to ``name``, or ``""``."""
    near = difflib.get_close_matches(str(name), list(valid), n=1)
    return f"did you mean {near[0]!r}? " if near else ""
