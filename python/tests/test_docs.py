"""The documentation checked against the code.

* Every `lunarlab <subcommand> ...` command line in README.md and docs/*.md
  (code blocks, and inline code that starts with `lunarlab `) names a
  subcommand that exists and only flags its `--help` lists.
* docs/configuration.md's key tables list exactly the keys of a resolved
  configuration, each with the default written there.
* Every relative link in README.md and docs/*.md points to a file that
  exists; the README links every docs/ page and names every crate.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from functools import lru_cache
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
DOCS = REPO / "docs"
PAGES = [README, *sorted(DOCS.glob("*.md"))]


def page_id(path: Path) -> str:
    return str(path.relative_to(REPO))


# --------------------------------------------------------------------------
# command lines


FENCE = re.compile(r"^```[^\n]*\n(.*?)^```", re.S | re.M)
INLINE = re.compile(r"(?<!`)`([^`\n]+)`(?!`)")


def code_blocks(text: str) -> list[str]:
    return [m.group(1) for m in FENCE.finditer(text)]


def prose(text: str) -> str:
    return FENCE.sub("", text)


def joined_lines(block: str) -> list[str]:
    """The block's lines, with backslash continuations joined."""
    lines, current = [], ""
    for raw in block.splitlines():
        if raw.rstrip().endswith("\\"):
            current += raw.rstrip()[:-1] + " "
        else:
            lines.append(current + raw)
            current = ""
    if current:
        lines.append(current)
    return lines


def lunarlab_words(line: str) -> list[str] | None:
    """The words after `lunarlab` of a command line that runs it, or None."""
    line = line.strip()
    if line.startswith("$ "):
        line = line[2:]
    try:
        words = shlex.split(line, comments=True)
    except ValueError:
        return None
    if not words:
        return None
    if words[0].endswith("lunarlab") and Path(words[0]).name == "lunarlab":
        return words[1:]
    # cargo run ... -p lunarlab-cli -- <args>
    if words[:2] == ["cargo", "run"] and "lunarlab-cli" in words and "--" in words:
        return words[words.index("--") + 1 :]
    return None


def commands() -> list[tuple[str, list[str]]]:
    found = []
    for page in PAGES:
        text = page.read_text()
        for block in code_blocks(text):
            for line in joined_lines(block):
                # `a && b`: each part is its own command
                for part in re.split(r"&&|\|\||;|\|", line):
                    words = lunarlab_words(part)
                    if words:
                        found.append((page_id(page), words))
        for span in INLINE.findall(prose(text)):
            if re.match(r"^lunarlab [a-z]", span):
                words = lunarlab_words(span)
                if words:
                    found.append((page_id(page), words))
    return found


@lru_cache(maxsize=None)
def help_text(binary: str, subcommand: str | None) -> str:
    args = [binary] + ([subcommand] if subcommand else []) + ["--help"]
    done = subprocess.run(args, capture_output=True, text=True, check=True)
    return done.stdout


def subcommands(binary: str) -> set[str]:
    text = help_text(binary, None)
    section = text.split("Commands:", 1)[1].split("Options:", 1)[0]
    return {line.split()[0] for line in section.splitlines() if line.strip()}


def test_the_docs_name_lunarlab_commands() -> None:
    assert len(commands()) > 40, "the docs' command lines were not found"


@pytest.mark.parametrize(
    "page, words", commands(), ids=lambda x: x if isinstance(x, str) else " ".join(x)
)
def test_command_lines_use_real_subcommands_and_flags(
    lunarlab_bin: Path, page: str, words: list[str]
) -> None:
    binary = str(lunarlab_bin)
    assert words, f"{page}: `lunarlab` without a subcommand"
    subcommand = words[0]
    assert subcommand in subcommands(binary) - {"help"}, (
        f"{page}: `lunarlab {subcommand}` is not a subcommand of lunarlab"
    )
    usage = help_text(binary, subcommand)
    for word in words[1:]:
        if not word.startswith("--") or word == "--":
            continue
        flag = word.split("=", 1)[0]
        assert re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", usage), (
            f"{page}: `lunarlab {subcommand}` has no flag {flag} "
            f"(command: lunarlab {' '.join(words)})"
        )


# --------------------------------------------------------------------------
# configuration keys


def flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat = {}
    for key, value in table.items():
        if isinstance(value, dict):
            flat.update(flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def resolved(tmp_path: Path, algo: str, sets: list[str], tag: str = "") -> dict[str, Any]:
    """Every key of the configuration `lunarlab train --algo ALGO` resolves
    to (the paper's protocol), read back from the run folder's config.toml."""
    if sys.version_info < (3, 11):
        pytest.skip("tomllib needs Python 3.11")
    import tomllib

    from lunarlab import _lunarlab

    out = tmp_path / f"{algo}-{len(sets)}{tag}"
    _lunarlab.create_run(
        preset=None,
        algo=algo,
        heuristic=None,
        protocol="paper",
        config_file=None,
        sets=sets,
        seeds=[0],
        out=str(out),
        force=False,
        command=["test"],
    )
    with open(out / "config.toml", "rb") as f:
        return flatten(tomllib.load(f))


def toml_value(text: str) -> Any:
    import tomllib

    return tomllib.loads(f"v = {text}")["v"]


def toml_text(value: Any) -> str:
    """A scalar as TOML writes it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def documented(family: str) -> dict[str, Any]:
    """The `<!-- config-keys: FAMILY -->` table of docs/configuration.md:
    first column the dotted key in backticks, second its default as TOML in
    backticks."""
    if sys.version_info < (3, 11):
        pytest.skip("tomllib needs Python 3.11")
    text = (DOCS / "configuration.md").read_text()
    marker = f"<!-- config-keys: {family} -->"
    assert text.count(marker) == 1, f"configuration.md has no single {marker}"
    rows = {}
    for line in text.split(marker, 1)[1].lstrip("\n").splitlines():
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0] in ("key", "") or set(cells[0]) <= set("-: "):
            continue
        key = re.fullmatch(r"`([a-z0-9_.]+)`", cells[0])
        default = re.fullmatch(r"`(.+)`", cells[1])
        assert key and default, f"configuration.md ({family}): bad row {line!r}"
        assert key.group(1) not in rows, f"{key.group(1)} is documented twice"
        rows[key.group(1)] = toml_value(default.group(1))
    assert rows, f"configuration.md's {family} table is empty"
    return rows


def assert_same(docs: dict[str, Any], truth: dict[str, Any], what: str) -> None:
    missing = sorted(set(truth) - set(docs))
    extra = sorted(set(docs) - set(truth))
    assert not missing, f"{what}: keys not in docs/configuration.md: {missing}"
    assert not extra, f"{what}: docs/configuration.md documents keys that do not exist: {extra}"
    wrong = {k: (docs[k], truth[k]) for k in docs if docs[k] != truth[k]}
    assert not wrong, f"{what}: documented defaults (docs, code) differ: {wrong}"


@pytest.mark.parametrize(
    "algo, family", [("dqn", "dqn"), ("q-learning", "tabular"), ("sac", "continuous")]
)
def test_configuration_documents_every_key_and_default(
    tmp_path: Path, algo: str, family: str
) -> None:
    shared, own = documented("shared"), documented(family)
    # The continuous family's own table gives env.continuous its default.
    both = set(shared) & set(own) - ({"env.continuous"} if family == "continuous" else set())
    assert not both, f"keys both shared and {family}: {both}"
    assert_same({**shared, **own}, resolved(tmp_path, algo, []), f"--algo {algo}")


# The switches that turn each optional table on; each documented default is
# checked below to be the value that leaves its key out of config.toml.
SWITCHES = {
    "dqn": [
        "n_step=3",
        "dueling=true",
        "layer_norm=true",
        "prioritized.enabled=true",
        "guide.demo_episodes=20",
        "guide.demos=DEMOS",
        "guide.pretrain_updates=1",
        "guide.margin_decay_steps=1",
        "gradient_steps=2",
        "learning_starts=1",
        "epsilon_decay_steps=1",
        "target_update_every=1",
        "reset.every_updates=1",
        "validation.race=true",
        "validation.every_steps=1",
        "log.tensorboard=tb",
    ],
    "q-learning": ["validation.race=true", "validation.every_steps=1", "log.tensorboard=tb"],
    "sac": [
        "guide.demo_episodes=20",
        "guide.pretrain_updates=1",
        "guide.demos=DEMOS",
        "validation.race=true",
        "validation.every_steps=1",
        "log.tensorboard=tb",
    ],
}


@pytest.mark.parametrize(
    "algo, family", [("dqn", "dqn-optional"), ("q-learning", None), ("sac", "continuous-optional")]
)
def test_configuration_documents_the_optional_keys(
    tmp_path: Path, algo: str, family: str | None
) -> None:
    base = resolved(tmp_path, algo, [])
    import lunarlab

    continuous = algo == "sac"
    demos = lunarlab.record_demos(
        (lambda obs: [0.0, 0.0]) if continuous else (lambda obs: 0), seeds=range(20),
        out=tmp_path / "demos.jsonl", batched=False, env_kwargs={"continuous": continuous},
    )
    on = resolved(tmp_path, algo, [s.replace("DEMOS", toml_text(str(demos))) for s in SWITCHES[algo]])
    optional = {k: v for k, v in on.items() if k not in base}
    docs = dict(documented("shared-optional"))
    if family:
        docs.update(documented(family))
    # keys always written (guide.demo_episodes of the continuous family) only switch
    switched = {s.split("=")[0] for s in SWITCHES[algo]} - {"validation.race"} - set(base)
    assert_same(
        {k: v for k, v in docs.items() if k not in switched},
        {k: v for k, v in optional.items() if k not in switched},
        f"--algo {algo} with {SWITCHES[algo]}",
    )
    assert switched <= set(docs), f"undocumented switches: {switched - set(docs)}"
    for key in switched:
        # the documented default is the value that leaves the table off
        off = resolved(tmp_path, algo, [f"{key}={toml_text(docs[key])}"], tag=key)
        assert key not in off and set(off) == set(base), (
            f"{key} = {docs[key]!r} (its documented default) does not leave it off"
        )


# --------------------------------------------------------------------------
# links


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def links() -> list[tuple[str, str]]:
    found = []
    for page in PAGES:
        for target in LINK.findall(prose(page.read_text())):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue
            found.append((page_id(page), target))
    return found


def anchors(page: Path) -> set[str]:
    """GitHub's anchors for a page's headings."""
    out = set()
    for line in prose(page.read_text()).splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            title = re.sub(r"[^\w\- ]", "", title)
            out.add(title.replace(" ", "-"))
    return out


def test_the_docs_have_links() -> None:
    assert len(links()) > 30


@pytest.mark.parametrize("page, target", links())
def test_relative_links_point_to_files(page: str, target: str) -> None:
    path, _, anchor = target.partition("#")
    resolved_path = (REPO / page).parent / path
    assert resolved_path.exists(), f"{page} links {target}, which does not exist"
    if anchor and resolved_path.suffix == ".md":
        assert anchor in anchors(resolved_path), (
            f"{page} links {target}: no heading #{anchor} in {path}"
        )


def test_the_readme_links_every_docs_page_and_names_every_crate() -> None:
    text = README.read_text()
    for page in sorted(DOCS.glob("*.md")):
        assert f"](docs/{page.name})" in text, f"README.md does not link docs/{page.name}"
    for crate in sorted(p.name for p in (REPO / "crates").iterdir() if p.is_dir()):
        assert f"`crates/{crate}`" in text, f"README.md's layout does not list {crate}"
