"""The README cannot go stale: every shell block it shows with output is run and compared.

A block is a fenced code block whose first line starts with ``$ ``: each ``$ COMMAND`` line is run
with bash in a fresh workspace (copies of the repository's ``configs/``, ``data/``,
``sample_routes/`` and ``fleets/``, so outputs such as ``out/`` land in the workspace), in the
order of the block, and what it prints (stdout and stderr together, as a terminal shows them)
must equal the lines that follow it up to the next ``$`` line. A block with no ``$`` line is run
when an HTML comment ``<!-- readme-check: COMMAND -->`` stands right before it (the quick
start's output).

A line ``...`` alone (indented or not) in the shown output stands for any number of printed
lines, as in doctest; the README uses it to show the lines a passage is about.

Compared after normalising what legitimately differs between two runs or machines
(:data:`NORMALISE`): timings, and the repository's or workspace's absolute path, written
``/path/to/riskroute`` in the README. Nothing else: counts, numbers, verdicts and file lists
must be the README's to the character.

A plain ``riskroute ARGS`` command (no pipe, redirection, variable or other shell syntax,
:func:`in_process_args`; globs are expanded by bash itself, :func:`globbed_args`) runs in this
test's process through ``riskroute.cli.main``, the function the console script calls, with the
same working folder, environment and interleaved output: a fresh interpreter would only add its
start-up (0.5–1.5 s of imports per command; the blocks took 85 s of CPU as processes, 58 s this
way). The quick start (the block with the ``readme-check`` directive) and every other command
with shell syntax run as real processes through bash, so the installed console script is run as
the README shows it too.

The Markdown itself must be well formed (:func:`test_markdown_is_well_formed`): every fence that
opens is closed, so prose and code cannot swap when the file is rendered.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from markdown_it import MarkdownIt

from helpers import REPO

DOCUMENTS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
LINKED = ("configs", "data", "sample_routes", "fleets")
DIRECTIVE = re.compile(r"<!--\s*readme-check:\s*(?P<command>.+?)\s*-->")

#: (pattern, replacement) applied to expected and actual output alike.
NORMALISE: tuple[tuple[re.Pattern[str], str], ...] = (
    (re.compile(r"\[\d+(\.\d+)? s\]"), "[T s]"),  # check: time per config
    (re.compile(r"in \d+(\.\d+)? s \(\d+(\.\d+)? runs/s\)"), "in T s (R runs/s)"),  # sensitivity
    (re.compile(r"\d+(\.\d+)? (routes|runs)/s"), r"R \2/s"),
    (re.compile(r"\b(compute|wall|took|in|map|plan) \d+(\.\d+)? s\b"), r"\1 T s"),
)


@dataclass(frozen=True)
class Command:
    line: int  # 1-based line of the command in its document
    command: str
    expected: list[str]


@dataclass(frozen=True)
class Block:
    document: Path
    line: int  # 1-based line of the opening fence
    commands: tuple[Command, ...]
    quick_start: bool = False  # the block shown by a readme-check directive: real processes

    @property
    def id(self) -> str:
        return f"{self.document.name}:{self.line}"


def fences(text: str) -> list[tuple[int, int, str]]:
    """(first line, last line, content) of every fenced block, lines 0-based (markdown-it)."""
    out = []
    for token in MarkdownIt("commonmark").parse(text):
        if token.type == "fence" and token.map is not None:
            out.append((token.map[0], token.map[1] - 1, token.content))
    return out


def shell_blocks(document: Path) -> list[Block]:
    """The blocks of ``document`` that show commands with their output."""
    text = document.read_text(encoding="utf-8")
    lines = text.splitlines()
    blocks = []
    for first, _last, content in fences(text):
        body = content.rstrip("\n").split("\n")
        commands: list[Command] = []
        previous = lines[first - 1] if first > 0 else ""
        directive = DIRECTIVE.search(previous) or (
            DIRECTIVE.search(lines[first - 2]) if first > 1 and not previous.strip() else None
        )
        is_shell = bool(body) and body[0].startswith("$ ")
        if is_shell:
            for offset, line in enumerate(body):
                if line.startswith("$ "):
                    commands.append(Command(first + 2 + offset, line[2:], []))
                else:
                    commands[-1].expected.append(line)
        elif directive:
            commands.append(Command(first + 1, directive["command"], body))
        if commands:
            blocks.append(Block(document, first + 1, tuple(commands), quick_start=not is_shell))
    return blocks


BLOCKS = [block for document in DOCUMENTS for block in shell_blocks(document)]


def normalise(text: str, paths: list[tuple[str, str]]) -> list[str]:
    """Lines with ``paths`` replaced (each (path, what the README writes)), timings normalised,
    trailing blanks dropped."""
    for path, shown in paths:
        text = text.replace(path, shown)
    for pattern, replacement in NORMALISE:
        text = pattern.sub(replacement, text)
    lines = [line.rstrip() for line in text.split("\n")]
    while lines and not lines[-1]:
        lines.pop()
    return lines


def matches(want: list[str], got: list[str]) -> bool:
    """Whether ``got`` is ``want`` line for line, a ``...`` line of ``want`` standing for any
    number of lines of ``got``."""
    if not want:
        return not got
    if want[0].strip() == "...":
        return any(matches(want[1:], got[i:]) for i in range(len(got) + 1))
    return bool(got) and got[0] == want[0] and matches(want[1:], got[1:])


def workspace(tmp_path: Path) -> Path:
    """A folder that looks like the repository to the README's commands: copies of its
    ``configs/``, ``data/``, ``sample_routes/`` and ``fleets/`` (1.4 MB), so paths print as they
    do in a clone and outputs such as ``out/`` land here."""
    root = tmp_path / "riskroute"
    for name in LINKED:
        shutil.copytree(REPO / name, root / name)
    return root


def shell_environment(tmp: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["COLUMNS"] = "100"
    env["TMPDIR"] = str(tmp)
    env["PYTHONUNBUFFERED"] = "1"  # stdout and stderr interleaved as on a terminal
    env.pop("RISKROUTE_DEBUG", None)
    return env


def markdown_problems(text: str, name: str) -> list[str]:
    """Fences that are not closed, or that hold a fence line (a fence went missing before it,
    so prose and code swapped from there on)."""
    lines = text.splitlines()
    problems = []
    for first, last, content in fences(text):
        opening = re.match(r"\s{0,3}(`{3,}|~{3,})", lines[first])
        closing = lines[last].strip() if first < last < len(lines) else ""
        if not opening or not closing.startswith(opening[1]) or closing.strip("`~"):
            problems.append(f"{name}:{first + 1}: the fence opened here is not closed")
        for offset, line in enumerate(content.split("\n")):
            if re.match(r"\s{0,3}(```|~~~)", line):
                problems.append(
                    f"{name}:{first + 2 + offset}: a fence line inside the block opened at line "
                    f"{first + 1} (a fence is missing before it)"
                )
    return problems


def test_markdown_is_well_formed():
    """Every fence in the README and docs/*.md is closed, and none holds a fence line."""
    problems = []
    for document in DOCUMENTS:
        problems += markdown_problems(document.read_text(encoding="utf-8"), document.name)
    assert problems == []


def test_the_readme_shows_commands_with_their_output():
    """The check has something to check: the quick start and the command blocks are found."""
    readme = [b for b in BLOCKS if b.document.name == "README.md"]
    commands = [c.command for b in readme for c in b.commands]
    assert "riskroute run configs/brooklyn.yaml" in commands  # the quick start
    assert len(commands) >= 15


def test_a_missing_fence_is_found():
    good = "# x\n\n```\n$ echo a\na\n```\n\nprose\n\n```yaml\na: 1\n```\n"
    assert markdown_problems(good, "good.md") == []
    unclosed = "# x\n\n```\n$ echo a\na\n```\n\nprose\n\n```bash\nno end\n"
    assert markdown_problems(unclosed, "a.md") == ["a.md:10: the fence opened here is not closed"]
    # the README's old defect: a block not closed, so the next fence closes it and the one after
    # opens a block of prose that runs into the next block's opening line
    swapped = "```\n$ a\nout\n\n## Next\n\nprose\n\n```\n$ b\n```\nprose\n```yaml\nk: v\n```\n"
    problems = markdown_problems(swapped, "b.md")
    assert problems and "b.md:13: a fence line inside the block opened at line 11" in problems[0]


def test_an_ellipsis_line_stands_for_any_lines():
    assert matches(["a", "  ...", "d"], ["a", "b", "c", "d"])
    assert matches(["a", "...", "d"], ["a", "d"])
    assert not matches(["a", "...", "d"], ["a", "b", "c"])
    assert not matches(["a", "b"], ["a", "b", "c"])  # no ellipsis: every line is shown


def test_normalisation_keeps_numbers_and_drops_only_timings():
    text = "PASS a [1.18 s]\n/repo/x: 4.72e-07 in 126.3 s (36 runs/s)\n"
    got = normalise(text, [("/repo", "/path/to/riskroute")])
    assert got == ["PASS a [T s]", "/path/to/riskroute/x: 4.72e-07 in T s (R runs/s)"]
    assert normalise("fatalities / hour 4.72e-07", []) != normalise(
        "fatalities / hour 4.73e-07", []
    )


#: characters that make a command line more than ``riskroute`` and its words
SHELL_SYNTAX = re.compile(r"[|&;<>()$`*?\[\]{}~\\!#]")


def in_process_args(command: str) -> list[str] | None:
    """The arguments of a plain ``riskroute ARGS`` command line, or None when bash must run it:
    another program, or shell syntax (pipes, redirections, globs, variables, substitutions)
    outside single quotes.

    Words are split as bash splits them (:func:`shlex.split`); inside single quotes every
    character is literal, as in bash; inside double quotes ``$``, backquote, backslash and ``!``
    send the line to bash.
    """
    try:
        words = shlex.split(command)
    except ValueError:
        return None
    if not words or words[0] != "riskroute":
        return None
    double_quoted = re.findall(r'"([^"]*)"', re.sub(r"'[^']*'", "", command))
    unquoted = re.sub(r"'[^']*'|\"[^\"]*\"", "", command)
    if SHELL_SYNTAX.search(unquoted) or any(re.search(r"[$`\\!]", q) for q in double_quoted):
        return None
    return words[1:]


#: the shell syntax that only expands words: globs
GLOB = re.compile(r"[*?\[\]]")


def globbed_args(command: str, cwd: Path, env: dict[str, str]) -> list[str] | None:
    """The arguments of ``riskroute ARGS`` whose only shell syntax is globs, expanded by bash
    itself (``printf '%s\\0'`` of the words, in ``cwd``: bash's matching and sort order), or
    None for any other command."""
    if in_process_args(GLOB.sub("", command)) is None or not GLOB.search(command):
        return None
    words = subprocess.run(
        ["bash", "-c", "printf '%s\\0' " + command[len("riskroute ") :]],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    ).stdout
    return words.split("\0")[:-1]


def in_bash(command: str, cwd: Path, env: dict[str, str]) -> str:
    """What ``bash -c COMMAND`` prints (stdout and stderr interleaved)."""
    return subprocess.run(
        ["bash", "-c", command],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=600,
        stdin=subprocess.DEVNULL,
    ).stdout


def in_this_process(args: list[str], cwd: Path, env: dict[str, str], monkeypatch) -> str:
    """What ``riskroute ARGS`` prints, run by ``riskroute.cli.main`` in this process from ``cwd``
    with the environment ``env`` (stdout and stderr interleaved, as in a terminal); an exception
    that escaped the command is appended, so that a mismatch shows it."""
    import tempfile

    from click.testing import CliRunner

    from riskroute.cli import main

    monkeypatch.chdir(cwd)
    for name, value in env.items():
        if os.environ.get(name) != value:
            monkeypatch.setenv(name, value)
    for name in set(os.environ) - set(env):
        monkeypatch.delenv(name)
    monkeypatch.setattr(tempfile, "tempdir", None)  # read TMPDIR again
    result = CliRunner().invoke(main, args, prog_name="riskroute")
    printed = result.output
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        printed += f"\n[exception: {result.exception!r}]"
    return printed


def test_only_plain_riskroute_commands_run_in_process():
    assert in_process_args("riskroute run configs/brooklyn.yaml") == [
        "run",
        "configs/brooklyn.yaml",
    ]
    quoted = "riskroute run c.yaml --set 'output.formats=[json,csv]' --out out/x"
    words = ["run", "c.yaml", "--set", "output.formats=[json,csv]", "--out", "out/x"]
    assert in_process_args(quoted) == words
    assert in_process_args("riskroute run c.yaml --set 'a=$(touch x)'")[-1] == "a=$(touch x)"
    for command in (
        "riskroute convert a.plan --to waypoints | head -4",
        "riskroute check configs/*.yaml",
        "riskroute run c.yaml > out.txt",
        "riskroute run $HOME/c.yaml",
        "riskroute run c.yaml && ls out",
        "jq -c . out/summary.json",
        "riskroute run 'unclosed",
        'riskroute run c.yaml --set "a=$(touch x)"',
    ):
        assert in_process_args(command) is None, command


def test_bash_expands_the_globs_of_a_riskroute_command(tmp_path):
    for name in ("b_map.yaml", "b.yaml", "a.yaml", "notes.txt"):
        (tmp_path / name).write_text("")
    env = shell_environment(tmp_path)
    got = globbed_args("riskroute check *.yaml --set 'a=[1]'", tmp_path, env)
    listed = subprocess.run(
        ["bash", "-c", "ls -d *.yaml"], cwd=tmp_path, env=env, capture_output=True, text=True
    ).stdout.split()
    assert got == ["check", *listed, "--set", "a=[1]"] and len(listed) == 3
    assert globbed_args("riskroute check a.yaml", tmp_path, env) is None  # nothing to expand
    assert globbed_args("riskroute check *.yaml | head -1", tmp_path, env) is None
    assert globbed_args("ls *.yaml", tmp_path, env) is None


def test_the_quick_start_runs_as_a_real_process():
    quick = [b for b in BLOCKS if b.quick_start]
    assert [c.command for b in quick for c in b.commands] == ["riskroute run configs/brooklyn.yaml"]


@pytest.mark.slow
@pytest.mark.parametrize("block", BLOCKS, ids=[b.id for b in BLOCKS])
def test_shown_output_is_what_the_command_prints(block: Block, tmp_path: Path, monkeypatch):
    if shutil.which("jq") is None and any(c.command.startswith("jq ") for c in block.commands):
        pytest.skip("jq is not installed (.ci/run installs it)")
    root = workspace(tmp_path)
    env = shell_environment(tmp_path)
    mismatches = []
    for command in block.commands:
        line = command.command.replace("/tmp/", f"{tmp_path}/")
        args = None if block.quick_start else in_process_args(line)
        if args is None and not block.quick_start:
            args = globbed_args(line, root, env)
        if args is None:
            printed = in_bash(line, root, env)
        else:
            printed = in_this_process(args, root, env, monkeypatch)
        paths = [
            (str(root), "/path/to/riskroute"),
            (f"{tmp_path}/", "/tmp/"),
            (str(REPO), "/path/to/riskroute"),
        ]
        got = normalise(printed, paths)
        want = normalise("\n".join(command.expected), [])
        if not matches(want, got):
            mismatches.append(
                f"{block.document.name}:{command.line}: $ {command.command}\n"
                + "\n".join(f"  README : {line}" for line in want)
                + "\n"
                + "\n".join(f"  printed: {line}" for line in got)
            )
    assert not mismatches, "\n".join(mismatches)
