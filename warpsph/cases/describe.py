"""A builder's arguments as ``warpsph run --describe CASE`` and ``--list`` show them, read from
the one place they are written: the builder's signature (names, defaults, annotations) and
the ``Arguments:`` section of its docstring, one line per argument::

    Arguments:
        gap: distance between the plates [m], > 0
        n_across: particles across the gap, integer >= 4
        length: periodic length [m], > 0 (default: the gap)
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)

A line is ``name: what it is [unit], bound``; the unit (in brackets) and the bound (after the
last comma: ``> 0``, ``>= 0``, ``integer >= 4``, ``one of a, b``, ``< 90``) are optional and a
note in parentheses may follow. ``tests/test_describe.py`` checks that every argument of every
registered builder has its line and that each bound written here is one the builder enforces.
"""

from __future__ import annotations

import inspect
import re
import textwrap
from dataclasses import dataclass
from typing import Any

from .registry import CASES, RegisteredCase, registered_case

_LINE = re.compile(r"^(\*\*)?(\w+):\s+(.*)$")
_UNIT = re.compile(r"\[([^\]]+)\]")
_BOUND = re.compile(r"^(?:(?P<int>integer)\s*)?(?P<op>>=|<=|>|<)\s*(?P<value>[-+0-9.eE]+)$")
_NOTE = re.compile(r"\s*\(([^()]*)\)\s*$")


@dataclass(frozen=True)
class Argument:
    """One argument of a builder: name, default (``REQUIRED`` when it has none), the type as
    annotated, what it is, its unit, its bound as written, a note (e.g. what None means)."""

    name: str
    default: Any
    annotation: str
    text: str
    unit: str | None
    bound: str | None
    note: str | None
    var_keyword: bool = False

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def checks(self) -> list[tuple[str, Any]]:
        """The bound as (op, value) pairs: ("integer", None), (">=", 4.0), ("one of", (...))."""
        if not self.bound:
            return []
        if self.bound.startswith("one of "):
            return [("one of", tuple(s.strip() for s in self.bound[len("one of "):].split(",")))]
        m = _BOUND.match(self.bound)
        if not m:
            return []
        out = [("integer", None)] if m.group("int") else []
        return out + [(m.group("op"), float(m.group("value")))]


class _Required:
    def __repr__(self) -> str:
        return "required"


REQUIRED = _Required()


def documented_lines(builder) -> dict[str, str]:
    """name -> the text of its line in the docstring's ``Arguments:`` section."""
    doc = inspect.getdoc(builder) or ""
    out, inside = {}, False
    for line in doc.splitlines():
        if line.strip() == "Arguments:":
            inside = True
            continue
        if inside:
            if not line.strip():
                break
            if not line.startswith("    "):
                break
            m = _LINE.match(line.strip())
            if m:
                out[m.group(2)] = m.group(3).strip()
            elif out:  # a continuation line
                last = next(reversed(out))
                out[last] += " " + line.strip()
    return out


def description(builder) -> str:
    """The docstring before its ``Arguments:`` section, paragraphs kept, lines joined."""
    doc = (inspect.getdoc(builder) or "").split("\nArguments:")[0]
    return "\n\n".join(" ".join(p.split()) for p in doc.strip().split("\n\n") if p.strip())


def _split(text: str) -> tuple[str, str | None, str | None, str | None]:
    """(what, unit, bound, note) of a documented line ``what [unit], bound (note)``."""
    note = None
    m = _NOTE.search(text)
    if m:
        note, text = m.group(1), text[: m.start()].rstrip()
    bound = None
    head, sep, tail = text.rpartition(", ")
    if "one of " in text:  # the choices themselves hold commas
        i = text.index("one of ")
        text, bound = text[:i].rstrip(", "), text[i:]
    elif sep and _BOUND.match(tail):
        text, bound = head, tail
    elif _BOUND.match(text):
        text, bound = "", text
    unit = None
    units = list(_UNIT.finditer(text))
    if units:
        unit = units[-1].group(1)
        text = text[: units[-1].start()] + text[units[-1].end():]
    return " ".join(text.split()).rstrip(","), unit, bound, note


def arguments(builder) -> list[Argument]:
    """The builder's arguments in signature order, with what its docstring says of each."""
    lines = documented_lines(builder)
    out = []
    for name, p in inspect.signature(builder).parameters.items():
        if p.kind == p.VAR_POSITIONAL:
            continue
        text, unit, bound, note = _split(lines.get(name, ""))
        annotation = p.annotation if isinstance(p.annotation, str) else (
            "" if p.annotation is inspect.Parameter.empty else getattr(p.annotation, "__name__", str(p.annotation)))
        if not annotation and p.default not in (inspect.Parameter.empty, None):
            annotation = type(p.default).__name__
        default = REQUIRED if p.default is inspect.Parameter.empty else p.default
        out.append(Argument(name, default, annotation, text, unit, bound, note, p.kind == p.VAR_KEYWORD))
    return out


def _default_text(arg: Argument) -> str:
    if arg.var_keyword:
        return ""
    if arg.required:
        return "required"
    if isinstance(arg.default, str):
        return f'"{arg.default}"'
    if isinstance(arg.default, float):
        return f"{arg.default:g}"
    return repr(arg.default)


def describe(name: str) -> str:
    """``warpsph run --describe NAME``: the description, then a table of the arguments."""
    entry = registered_case(name, where="--describe ")
    head = [f"{entry.name} (case file: [case] builder = \"{entry.name}\"; built by "
            f"{entry.builder.__module__}.{entry.builder.__name__})"]
    for para in description(entry.builder).split("\n\n"):
        head += textwrap.wrap(para, 96, initial_indent="  ", subsequent_indent="  ")
    if entry.default_end_time:
        head.append(f"  default end time (warpsph run {entry.name}): {entry.default_end_time:g} s")
    args = arguments(entry.builder)
    rows = [("argument", "default", "unit", "bound", "what it is")]
    for a in args:
        what = a.text + (f" ({a.note})" if a.note else "")
        rows.append((("**" if a.var_keyword else "") + a.name, _default_text(a), a.unit or "", a.bound or "", what))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    table = ["  " + "  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4] for r in rows]
    table.insert(1, "  " + "  ".join("-" * w for w in widths) + "  " + "-" * 10)
    foot = ["  [fluid] density and viscosity reach the builder as its arguments of those names; the other",
            "  [numerics] keys (warpsph/config/schema.py) are passed on as NumericsParams fields."]
    return "\n".join(head + [""] + table + [""] + foot)


def signature_line(entry: RegisteredCase) -> str:
    """The arguments with their defaults and units, for ``--list``."""
    parts = []
    for a in arguments(entry.builder):
        if a.var_keyword:
            parts.append("[numerics] keys")
            continue
        unit = f" {a.unit}" if a.unit and a.unit != "-" and not a.required and a.default is not None else ""
        parts.append(f"{a.name}={_default_text(a)}{unit}")
    return ", ".join(parts)


def list_cases() -> str:
    """``warpsph run --list``: every registered case with its whole description and arguments."""
    lines = ["built-in cases (warpsph run NAME --out DIR, or [case] builder = NAME in a case file;",
             "warpsph run --describe NAME for the arguments' units and bounds):"]
    for name in sorted(CASES):
        entry = CASES[name]
        end = f" (default end time {entry.default_end_time:g} s)" if entry.default_end_time else ""
        lines.append("")
        lines.append(f"{name}{end}")
        for para in description(entry.builder).split("\n\n"):
            lines += textwrap.wrap(para, 96, initial_indent="  ", subsequent_indent="  ")
        lines += textwrap.wrap("arguments: " + signature_line(entry), 96, initial_indent="  ",
                               subsequent_indent="    ")
    return "\n".join(lines)


__all__ = ["Argument", "REQUIRED", "arguments", "describe", "description", "documented_lines", "list_cases",
           "signature_line"]
