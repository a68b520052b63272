"""Every command in README.md and docs/*.md stays runnable, or at least parsed
by its tool.

The convention (docs/cli.md, "Conventions"): shell commands live in
```console blocks; a command line starts with "$ " (a line ending in "\\"
continues it), every other line of the block is its output, and "[exit N]"
records an exit status. Other fences carry their language (python, c, cmake,
json, text); ```bash, ```sh, ```shell and untagged fences are not used, so no
command can hide from this test.

Each command is split at &&, ||, | and ; and each part is checked:
- `build/hydra-rt SUB [SUB2] ... --opt ...`: `hydra-rt SUB [SUB2] --help`
  exits 0 and names every --opt used (nested subcommands are read from the
  help's "Subcommands:" list); an unknown subcommand is accepted only when
  the transcript records "[exit 2]" and it does exit 2;
- `python3 -m MODULE ... --opt`: `python3 -m MODULE --help` likewise
  (models.torchrun: its own options, then the module after its inner -m);
- `python3 path/script.py ...`: the script exists; with argparse, its --help
  names every --opt, else it compiles;
- `bash scripts/X.sh`: the script exists and `bash -n` parses it;
- `build/...` binaries (benchmarks): they exist in the build dir, --help exits
  0 or prints a "usage:" line (the benchmarks exit 2 after it), and names every
  --opt;
- anything else: `shutil.which` finds the tool, or ALLOWED says why not.
The binaries are found as the other tests find them
(exporter.runtime_cli.hydra_rt_path: $HYDRA_RT, else $HYDRA_BUILD_DIR, else
build/)."""
import functools
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if REPO not in sys.path:
    sys.path.insert(0, REPO)

from exporter.runtime_cli import hydra_rt_path  # noqa: E402

PYTHON = ("python3", "/usr/bin/python3")
FENCE_TAGS = {"console", "python", "c", "cpp", "cmake", "json", "text"}

# Programs that neither `shutil.which` nor a check above can vouch for.
ALLOWED = {
    "cd": "a shell builtin",
    "./b/example": "the C example's binary, built by the cmake command before it on the same line",
    "build-ros/hydra_rt_node": "built by scripts/ros_test.sh (needs Debian's ROS packages); "
                               "ros/README.md documents its parameters",
    "example.py": "the Python example just above the transcript, saved by the reader",
    "live.py": "the live-loop example just above the transcript, saved by the reader",
    "quickstart.py": "the README's Python quickstart just above the transcript, saved by the reader",
}


def doc_files():
    return [os.path.join(REPO, "README.md")] + sorted(glob.glob(os.path.join(REPO, "docs", "*.md")))


# ---------------------------------------------------------------- extraction

def fences(text):
    """[(tag, first_line_no, [lines])] of the fenced blocks of a markdown text."""
    blocks, lines, i = [], text.split("\n"), 0
    while i < len(lines):
        m = re.match(r"^(\s*)```(.*)$", lines[i])
        if not m:
            i += 1
            continue
        tag, start, body = m.group(2).strip(), i + 2, []
        i += 1
        while i < len(lines) and not re.match(r"^\s*```\s*$", lines[i]):
            body.append(lines[i])
            i += 1
        blocks.append((tag, start, body))
        i += 1
    return blocks


def extract_commands(text):
    """[(line_no, command, output_lines)] from the ```console blocks of `text`."""
    commands = []
    for tag, start, body in fences(text):
        if tag != "console":
            continue
        j = 0
        while j < len(body):
            line = body[j]
            if not line.startswith("$ "):
                j += 1
                continue
            line_no, cmd = start + j, line[2:]
            while cmd.endswith("\\") and j + 1 < len(body):
                j += 1
                cmd = cmd[:-1] + " " + body[j].strip()
            j += 1
            output = []
            while j < len(body) and not body[j].startswith("$ "):
                output.append(body[j])
                j += 1
            commands.append((line_no, cmd.strip(), output))
    return commands


def segments(command):
    """The simple commands of a command line, as token lists (comments dropped,
    optional-argument brackets and "..." removed)."""
    lex = shlex.shlex(command, posix=True, punctuation_chars="|&;")
    lex.whitespace_split = True
    lex.commenters = "#"
    parts, cur = [], []
    for tok in lex:
        if tok in ("&&", "||", "|", ";", "&"):
            parts.append(cur)
            cur = []
            continue
        tok = tok.strip("[]")
        if tok and tok not in ("...", "…"):
            cur.append(tok)
    parts.append(cur)
    return [p for p in parts if p]


def long_options(tokens):
    """The --options a command uses (a --opt=value counts as --opt)."""
    return [t.split("=", 1)[0] for t in tokens if re.match(r"^--[A-Za-z]", t)]


def missing_options(tokens, help_text):
    return [o for o in long_options(tokens)
            if not re.search(r"(?<![\w-])" + re.escape(o) + r"(?![\w-])", help_text)]


# ---------------------------------------------------------------- checkers

@functools.lru_cache(maxsize=None)
def run_help(*argv):
    """(exit code, stdout + stderr) of `argv --help`, run from the repository root."""
    try:
        r = subprocess.run([*argv, "--help"], capture_output=True, text=True, cwd=REPO,
                           timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        return -1, str(e)
    return r.returncode, r.stdout + r.stderr


def subcommands(help_text):
    """The names listed under "Subcommands:" in a CLI11 help text."""
    names, inside = [], False
    for line in help_text.split("\n"):
        if line.startswith("Subcommands:"):
            inside = True
            continue
        if inside:
            m = re.match(r"^  (\S+)\s", line)
            if not m:
                break
            names.append(m.group(1))
    return names


def build_dir():
    return os.path.dirname(hydra_rt_path())


def check_hydra_rt(args, output):
    binary = hydra_rt_path()
    if not os.path.exists(binary):
        pytest.skip(f"{binary} is not built")
    path, i = [], 0
    rc, text = run_help(binary)
    while i < len(args) and args[i] in subcommands(text):
        path.append(args[i])
        rc, text = run_help(binary, *path)
        if rc != 0:
            return [f"hydra-rt {' '.join(path)} --help exited {rc}"]
        i += 1
    problems = []
    if i < len(args) and not args[i].startswith("-") and not path:
        # Not a subcommand: only a documented usage error may say so.
        if any(line.strip() == "[exit 2]" for line in output):
            r = subprocess.run([binary, *args], capture_output=True, text=True, cwd=REPO)
            if r.returncode != 2:
                problems.append(f"hydra-rt {' '.join(args)}: exit {r.returncode}, "
                                "the transcript says 2")
            return problems
        return [f"hydra-rt: '{args[i]}' is not a subcommand "
                f"(hydra-rt --help lists {', '.join(subcommands(text))})"]
    name = " ".join(["hydra-rt", *path])
    problems += [f"{name}: {o} is not in `{name} --help`" for o in missing_options(args[i:], text)]
    return problems


def check_python_module(module, args):
    if module == "models.torchrun" and "-m" in args:
        k = args.index("-m")
        inner = args[k + 1:]
        return (check_python_module(module, args[:k])
                + (check_python_module(inner[0], inner[1:]) if inner else []))
    rc, text = run_help(PYTHON[1], "-m", module)
    if rc != 0:
        return [f"python3 -m {module} --help exited {rc}: {text.strip()[-200:]}"]
    return [f"python3 -m {module}: {o} is not in its --help" for o in missing_options(args, text)]


def check_python_script(script, args):
    if script in ALLOWED:
        return []
    path = os.path.join(REPO, script)
    if not os.path.isfile(path):
        return [f"python3 {script}: no such script in the repository"]
    with open(path) as f:
        source = f.read()
    if "argparse" not in source:  # its argv is positional: --help would be taken as an argument
        try:
            compile(source, path, "exec")
        except SyntaxError as e:
            return [f"python3 {script}: does not compile: {e}"]
        return [f"python3 {script}: {o} (the script takes no options)" for o in long_options(args)]
    rc, text = run_help(PYTHON[1], script)
    if rc != 0:
        return [f"python3 {script} --help exited {rc}"]
    return [f"python3 {script}: {o} is not in its --help" for o in missing_options(args, text)]


def check_bash_script(script):
    path = os.path.join(REPO, script)
    if not os.path.isfile(path):
        return [f"bash {script}: no such script"]
    r = subprocess.run(["bash", "-n", path], capture_output=True, text=True)
    return [] if r.returncode == 0 else [f"bash -n {script}: {r.stderr.strip()}"]


def check_built(program, args):
    if not os.path.exists(hydra_rt_path()):
        pytest.skip(f"{hydra_rt_path()} is not built")
    binary = os.path.join(build_dir(), program[len("build/"):])
    if not os.path.exists(binary):
        return [f"{program}: not in the build dir {build_dir()}"]
    rc, text = run_help(binary)
    # The benchmarks print their usage line and exit 2 on --help (not CLI11).
    if rc != 0 and not text.lstrip().lower().startswith("usage:"):
        return [f"{program} --help exited {rc} without a usage line"]
    return [f"{program}: {o} is not in its --help" for o in missing_options(args, text)]


def check_segment(tokens, output=()):
    """Problems (strings) with one simple command; [] when it checks out."""
    while tokens and re.match(r"^[A-Za-z_][A-Za-z0-9_]*=", tokens[0]):
        tokens = tokens[1:]  # VAR=value prefixes
    if not tokens:
        return []
    program, args = tokens[0], tokens[1:]
    if os.path.basename(program) == "hydra-rt":
        return check_hydra_rt(args, output)
    if program in PYTHON and args[:1] == ["-m"] and len(args) > 1:
        return check_python_module(args[1], args[2:])
    if program in PYTHON and args and args[0].endswith(".py"):
        return check_python_script(args[0], args[1:])
    if program == "bash" and args and args[0].endswith(".sh"):
        return check_bash_script(args[0])
    if program in ALLOWED:
        return []
    if program.startswith("build/"):
        return check_built(program, args)
    if shutil.which(program):
        return []
    return [f"{program}: not found on PATH and not in ALLOWED"]


def check_command(command, output=()):
    return [p for seg in segments(command) for p in check_segment(seg, output)]


# ---------------------------------------------------------------- the docs' commands

def collect():
    cases = []
    for path in doc_files():
        with open(path) as f:
            text = f.read()
        for line_no, cmd, output in extract_commands(text):
            cases.append(pytest.param(cmd, tuple(output),
                                      id=f"{os.path.relpath(path, REPO)}:{line_no}"))
    return cases


CASES = collect()


def test_docs_have_commands():
    assert len(CASES) > 50, "the extractor found almost no commands: is the convention kept?"


@pytest.mark.parametrize("command,output", CASES)
def test_doc_command(command, output):
    assert check_command(command, output) == []


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: os.path.relpath(p, REPO))
def test_fences_follow_the_convention(path):
    with open(path) as f:
        blocks = fences(f.read())
    bad = [f"line {start - 1}: ```{tag}" for tag, start, _ in blocks if tag not in FENCE_TAGS]
    assert bad == [], f"fence tags must be one of {sorted(FENCE_TAGS)} (shell: console, '$ ')"
    no_prompt = [f"line {start - 1}" for tag, start, body in blocks
                 if tag == "console" and not next((b for b in body if b.strip()), "").startswith("$ ")]
    assert no_prompt == [], "a console block starts with a '$ ' command"


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: os.path.relpath(p, REPO))
def test_relative_links_resolve(path):
    with open(path) as f:
        text = f.read()
    base = os.path.dirname(path)
    missing = []
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"^[a-z]+:", target):
            continue
        file, _, anchor = target.partition("#")
        file = os.path.join(base, file) if file else path
        if not os.path.exists(file):
            missing.append(target)
        elif anchor and file.endswith(".md") and anchor not in anchors(file):
            missing.append(target)
    assert missing == []


def anchors(path):
    """GitHub's heading anchors of a markdown file."""
    with open(path) as f:
        headings = [m.group(1) for m in re.finditer(r"^#+\s+(.*)$", f.read(), re.M)]
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in headings}


# ---------------------------------------------------------------- the checker can fail

SNIPPET = """\
Some text.

```console
$ build/hydra-rt check m.hblob m.href --atol 1e-4 --no-such-option 3
m.hblob: ... output, not a command
$ build/hydra-rt bench m.hblob \\
    --ticks 5 [--threads 2]   # a comment --not-an-option
[exit 0]
$ /usr/bin/python3 -m exporter.export --preset low_dim --out m.hblob --bogus-flag
$ bash scripts/no_such_script.sh && no-such-tool-xyz --help
$ build/hydra-rt nosuchcommand m.hblob
```

```python
print("not a command")
```
"""


def test_extractor_reads_the_convention():
    cmds = extract_commands(SNIPPET)
    assert [c for _, c, _ in cmds] == [
        "build/hydra-rt check m.hblob m.href --atol 1e-4 --no-such-option 3",
        "build/hydra-rt bench m.hblob  --ticks 5 [--threads 2]   # a comment --not-an-option",
        "/usr/bin/python3 -m exporter.export --preset low_dim --out m.hblob --bogus-flag",
        "bash scripts/no_such_script.sh && no-such-tool-xyz --help",
        "build/hydra-rt nosuchcommand m.hblob",
    ]
    assert cmds[0][2] == ["m.hblob: ... output, not a command"]
    assert segments(cmds[1][1]) == [["build/hydra-rt", "bench", "m.hblob", "--ticks", "5",
                                     "--threads", "2"]]
    assert segments(cmds[3][1]) == [["bash", "scripts/no_such_script.sh"],
                                    ["no-such-tool-xyz", "--help"]]


def test_checker_reports_bad_commands():
    if not os.path.exists(hydra_rt_path()):
        pytest.skip(f"{hydra_rt_path()} is not built")
    cmds = extract_commands(SNIPPET)
    check, bench, export, chain, unknown = [check_command(c, o) for _, c, o in cmds]
    assert len(check) == 1 and "--no-such-option" in check[0] and "hydra-rt check" in check[0]
    assert bench == []
    assert len(export) == 1 and "--bogus-flag" in export[0]
    assert any("no_such_script.sh" in p for p in chain)
    assert any("no-such-tool-xyz" in p for p in chain)
    assert len(unknown) == 1 and "nosuchcommand" in unknown[0]
    # An option of another subcommand is not accepted: --ticks is bench's, not check's.
    assert check_command("build/hydra-rt check m.hblob m.href --ticks 3") != []
    # Nested subcommands are followed: --task is sim demos', --atol is not.
    assert check_command("build/hydra-rt sim demos --task transport --out d") == []
    assert check_command("build/hydra-rt sim demos --atol 1") != []
