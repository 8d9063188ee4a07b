"""The docs cite only what exists: subcommands, their options, API names and signatures, files.

Citations are read from the Markdown code spans and fenced shell / Python blocks of README.md
and docs/*.md, and from their links:

- ``cdt SUB ...``: SUB is a subcommand (its ``--help`` succeeds), a sub-subcommand named after
  a group (``cdt cache list|clear``) is one of the group's, and every ``--option`` in the span
  is in that command's ``--help``;
- an ``--option`` cited on its own belongs to the command last named in the same paragraph, list
  item or table row (``cdt SUB`` or ``**SUB**``, or ``python SCRIPT``, whose source must hold it);
  with no command named there it must be an option of some subcommand or script;
- ``cdt_cli.a.b`` imports; a signature ``cdt_cli.f(...)`` / ``Map.m(...)`` in docs/api.md lists
  exactly the parameters of the real one (all of them, unless it says ``...``);
- a relative path (a token with a ``/``) or link target exists, relative to the repository or
  to the document.

tests/data/SOURCES.md names every file in tests/data.
"""

from __future__ import annotations

import importlib
import inspect
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest
from cli_run import run_cli
from data_paths import DATA, REPO

import cdt_cli

DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
OPTION = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")
WORD = re.compile(r"[a-z][a-z0-9-]*")
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```", re.S | re.M)
SPAN = re.compile(r"(?<!`)(`+)(?!`)(.+?)(?<!`)\1(?!`)", re.S)
BOLD = re.compile(r"\*\*([a-z][a-z-]*)\*\*")
LINK = re.compile(r"\]\(([^)\s]+)\)")
# A command line inside a span or a shell line: "cdt SUB ..." or "python SCRIPT.py ...".
CDT = re.compile(r"^cdt\s+([a-z][a-z-]*)(.*)$", re.S)
SCRIPT = re.compile(r"^python3?\s+(\S+\.py)(.*)$", re.S)
SIGNATURE = re.compile(r"^((?:cdt_cli|Map|Init|GoalResult)(?:\.\w+)+)\((.*)\)(?:\s*->.*)?$", re.S)
DOTTED = re.compile(r"\bcdt_cli(?:\.\w+)+")


@dataclass(frozen=True)
class Citation:
    doc: Path
    line: int
    text: str  # the code span, shell command or link target
    context: str | None  # the command the paragraph last named: "cdt SUB" or "python SCRIPT"
    kind: str  # "span", "shell", "python" or "link"

    def __str__(self) -> str:
        return f"{self.doc.relative_to(REPO)}:{self.line}: {self.text!r}"


def _blocks(text: str) -> Iterator[tuple[int, str]]:
    """(first line number, text) of each paragraph, list item and table row; fences blanked."""
    start, lines = 1, []
    for n, line in enumerate(text.split("\n"), 1):
        new_item = re.match(r"\s*([-*]|\d+\.)\s|\s*\|", line) is not None
        if (not line.strip() or new_item) and lines:
            yield start, "\n".join(lines)
            lines = []
        if line.strip():
            if not lines:
                start = n
            lines.append(line)
    if lines:
        yield start, "\n".join(lines)


def _commands(shell: str) -> Iterator[str]:
    """The simple commands of shell text: comments dropped, split at ``&&``, ``;``, ``|``."""
    for line in shell.splitlines():
        line = line.split("#", 1)[0]
        for part in re.split(r"&&|\|\||;|(?<![\w.])\|(?![\w.])", line):
            if part.strip():
                yield part.strip()


def _context_of(text: str) -> str | None:
    if m := CDT.match(text):
        return f"cdt {m.group(1)}"
    if m := SCRIPT.match(text):
        return f"python {m.group(1)}"
    return None


def citations(doc: Path) -> list[Citation]:
    text = doc.read_text()
    found: list[Citation] = []

    def blank(m: re.Match) -> str:  # keep line numbers, drop the fence from the prose
        lang, body = m.group(1), m.group(2)
        first = text.count("\n", 0, m.start()) + 2
        for i, line in enumerate(body.splitlines()):
            if lang in ("", "sh", "bash", "shell", "console"):
                found.extend(
                    Citation(doc, first + i, cmd, _context_of(cmd), "shell")
                    for cmd in _commands(line)
                    # an unlabelled fence may hold program output: only its command lines
                    if lang or cmd.split()[0] in ("cdt", "python", "python3", "pip")
                )
            elif lang == "python":
                found.extend(
                    Citation(doc, first + i, name, None, "python") for name in DOTTED.findall(line)
                )
        return "\n" * m.group(0).count("\n")

    prose = FENCE.sub(blank, text)
    for first, block in _blocks(prose):
        events = [(m.start(), "span", " ".join(m.group(2).split())) for m in SPAN.finditer(block)]
        events += [(m.start(), "bold", m.group(1)) for m in BOLD.finditer(block)]
        events += [(m.start(), "link", m.group(1)) for m in LINK.finditer(block)]
        context = None
        for pos, kind, value in sorted(events):
            line = first + block.count("\n", 0, pos)
            if kind == "bold":
                if value in subcommands():
                    context = f"cdt {value}"
                continue
            context = _context_of(value) or context
            found.append(Citation(doc, line, value, context, kind))
    return found


@cache
def cited(doc: Path) -> tuple[Citation, ...]:
    return tuple(citations(doc))


@cache
def help_text(*command: str) -> tuple[int, str]:
    """(exit code, output) of ``cdt COMMAND... --help``, wide enough that nothing is cut."""
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "240"
    try:
        code, out, err = run_cli(*command, "--help")
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old
    return code, out + err


@cache
def subcommands() -> frozenset[str]:
    """Every subcommand ``cdt --help`` names (checked one by one: its own --help succeeds)."""
    code, text = help_text()
    assert code == 0, text
    return frozenset(w for w in set(WORD.findall(text)) if _is_subcommand(w))


@cache
def _is_subcommand(word: str) -> bool:
    code, text = help_text(word)
    return code == 0 and re.search(rf"\bcdt {re.escape(word)}\b", text) is not None


def _is_group(sub: str) -> bool:
    """Whether ``cdt SUB`` takes a subcommand: its usage line says COMMAND or {a,b}."""
    usage = re.search(rf"[Uu]sage: cdt {re.escape(sub)}\b(.*)", help_text(sub)[1])
    return usage is not None and re.search(r"COMMAND|\{[a-z,-]+\}", usage.group(1)) is not None


@cache
def options_of(command: str) -> frozenset[str]:
    """The options a command accepts: from ``--help`` for cdt, from the source for a script."""
    kind, _, name = command.partition(" ")
    if kind == "python":
        return frozenset(OPTION.findall((REPO / name).read_text()))
    return frozenset(OPTION.findall(help_text(*name.split())[1]))


@cache
def every_option() -> frozenset[str]:
    scripts = [p for d in ("bench", "examples") for p in (REPO / d).glob("*.py")]
    found = set().union(options_of("cdt"), *(options_of(f"cdt {s}") for s in subcommands()))
    for p in scripts:
        found |= options_of(f"python {p.relative_to(REPO)}")
    return frozenset(found)


def _command_of(c: Citation) -> tuple[str, str] | None:
    """(command, the rest of the line) for a ``cdt SUB [SUBSUB] ...`` citation, checked."""
    m = CDT.match(c.text)
    if m is None:
        return None
    sub, rest = m.group(1), m.group(2)
    assert sub in subcommands(), f"{c}: 'cdt {sub}' is not a subcommand"
    head = rest.split(maxsplit=1)
    if head and _is_group(sub) and re.fullmatch(r"[a-z][a-z-]*(\|[a-z][a-z-]*)*", head[0]):
        names = head[0].split("|")
        listed = set(WORD.findall(help_text(sub)[1]))
        for name in names:
            assert name in listed, f"{c}: 'cdt {sub} {name}' is not a subcommand of {sub}"
        return f"cdt {sub} {names[0]}", head[1] if len(head) > 1 else ""
    return f"cdt {sub}", rest


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_docs_cite_commands(doc):
    for c in cited(doc):
        if c.kind not in ("span", "shell"):
            continue
        command = _command_of(c)
        if command is not None:
            name, rest = command
            missing = set(OPTION.findall(rest)) - options_of(name)
            assert not missing, f"{c}: {name} has no option {sorted(missing)}"
        elif c.kind == "span" and OPTION.match(c.text):
            # an option cited on its own, e.g. `--simplify EPS`: in the paragraph's command
            allowed = options_of(c.context) if c.context else every_option()
            missing = set(OPTION.findall(c.text)) - allowed
            assert not missing, f"{c}: {c.context or 'no command'} has no option {sorted(missing)}"
        elif c.kind == "span" and not SCRIPT.match(c.text):
            # an error message or a phrase naming an option: some command has it
            missing = set(OPTION.findall(c.text)) - every_option()
            assert not missing, f"{c}: no command has option {sorted(missing)}"


def _resolve(dotted: str):
    """The object named ``cdt_cli.a.b.c`` (longest importable module, then attributes)."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:]:
            obj = getattr(obj, name)
        return obj
    raise ImportError(dotted)


def _parameters(listed: str) -> tuple[list[str], bool]:
    """Parameter names of a signature as the docs write it, and whether it says ``...``."""
    names, partial, depth, part = [], False, 0, ""
    for ch in listed + ",":
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == "," and depth == 0:
            part = part.strip()
            if part == "...":
                partial = True
            elif part and part != "*":
                names.append(re.split(r"[=:]", part, maxsplit=1)[0].strip().lstrip("*"))
            part = ""
        else:
            part += ch
    return names, partial


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_docs_cite_api_names_that_exist(doc):
    checked = 0
    for c in cited(doc):
        if c.kind not in ("span", "python"):
            continue
        for dotted in DOTTED.findall(c.text):
            try:
                _resolve(dotted)
            except (ImportError, AttributeError) as e:
                pytest.fail(f"{c}: {dotted} does not exist ({e})")
            checked += 1
        m = SIGNATURE.match(c.text)
        if m is None:
            continue
        name = m.group(1)
        target = _resolve(name if name.startswith("cdt_cli.") else f"cdt_cli.{name}")
        actual = [p for p in inspect.signature(target).parameters if p != "self"]
        listed, partial = _parameters(m.group(2))
        unknown = set(listed) - set(actual)
        assert not unknown, f"{c}: {name} has no parameter {sorted(unknown)}"
        if not partial:
            assert listed == actual, f"{c}: {name} takes {actual}, the docs list {listed}"
        checked += 1
    if doc.name == "api.md":
        assert checked >= 10  # the reference section is being read


def test_api_reference_covers_the_public_names():
    text = (REPO / "docs" / "api.md").read_text()
    for name in cdt_cli.__all__:
        assert f"`{name}" in text or f"cdt_cli.{name}" in text, name


def _paths(c: Citation) -> Iterator[str]:
    if c.kind == "link":
        target = c.text.split("#", 1)[0]
        if target and not re.match(r"[a-z]+:", target):
            yield target
        return
    if c.kind == "python":
        return
    for token in c.text.split():
        token = token.strip("`'\"()[],;:")
        if "/" not in token or re.match(r"[a-z]+://|[/$~-]|\.\./", token):
            continue
        if re.search(r"[<>{}|=]|\.\.\.", token) or token.isupper():
            continue
        yield token


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_docs_cite_files_that_exist(doc):
    for c in cited(doc):
        for path in _paths(c):
            bases = [REPO, doc.parent]
            if "*" in path:
                ok = any(list(base.glob(path)) for base in bases)
            else:
                ok = any((base / path).exists() for base in bases)
            assert ok, f"{c}: {path} does not exist"


def test_docs_name_no_missing_design_document():
    for doc in [*DOCS, REPO / "maps" / "SOURCES.md"]:
        assert "design.md" not in doc.read_text(), doc


def test_every_test_data_file_is_credited():
    """Each file's name (without suffixes) and every folder on its path appear in SOURCES.md."""
    text = (DATA / "SOURCES.md").read_text()
    files = [p for p in DATA.rglob("*") if p.is_file() and not p.name.startswith(".")]
    assert len(files) > 10
    for p in files:
        if p.name == "SOURCES.md":
            continue
        rel = p.relative_to(DATA)
        for word in [*rel.parent.parts, p.name.split(".", 1)[0]]:
            assert word in text, f"tests/data/{rel}: '{word}' is not in tests/data/SOURCES.md"
