"""Generated documents: written only when asked, at full size, with what they came from.

Every generated doc (GENERATED below) starts with a provenance line, an HTML comment:

    <!-- generated: {"command": "python -m mjfinger.study.capability_doc --write", "mjfinger": "0.1.0",
         "date": "2026-12-17", "inputs_sha256": "...", "seconds": 2.7} -->

`inputs_sha256` is the hash of everything that decides the doc's numbers: the code of the
mjfinger package and of experiments/*.py (each module's syntax tree with its docstrings
removed, so comments, docstrings and layout do not count), and the data files
mjfinger/data/*.toml, models/*.xml|json and experiments/**/*.toml|csv|mot. `stale()`
recomputes it; tests/test_docs.py fails when a committed doc is stale, and
`mjfinger docs --write` (or `python -m mjfinger.docgen --write`) regenerates the stale
ones in order, `mjfinger docs NAME --write` one of them.

A generator prints its markdown on stdout unless `--write` is given; it then writes the
doc and its figures atomically (a temporary file renamed over it), never through a
symbolic link. `--quick` forms of a generator never write (they are not the doc).
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import datetime
import hashlib
import itertools
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from mjfinger import __version__
from mjfinger.core.assets import DATA_DIR, EXPERIMENTS_DIR, MODELS_DIR, PACKAGE_DIR, SOURCE_ROOT, cache_dir, source_root
from mjfinger.core.errors import ArgumentParser, UserError
from mjfinger.core.progress import outputs_outlive_their_reader
from mjfinger.io.outdir import write_file_atomic

REPO = SOURCE_ROOT or PACKAGE_DIR.parent  # the source checkout (an installed package has no docs to write)

GENERATED: dict[str, str] = {  # doc (repository path) -> the command that regenerates it, in dependency order
    "docs/readings.md": "python -m mjfinger.scorecard --readings --write",
    "docs/moment_arms.md": "python -m mjfinger.study.moment_arms --write",
    "docs/capability.md": "python -m mjfinger.study.capability_doc --write",
    "docs/transfers.md": "python -m mjfinger.study.transfers_doc --write",
    "docs/validation.md": "python -m mjfinger.study.validation --write",
    "docs/forward_validation.md": "python experiments/forward_validation.py --write",
    "docs/reproduction.md": "python -m mjfinger.scorecard --write",
    "docs/sensitivity.md": "python -m mjfinger.sensitivity results/sobol --write",
}
SENSITIVITY_BATCH = "mjfinger batch experiments/sweep_sobol.toml --out results/sobol --jobs 2"  # the batch it reads
PROVENANCE = re.compile(r"^<!-- generated: (\{.*\}) -->$", re.M)


def _code_digest(source: str) -> bytes:
    """A module's syntax tree without docstrings (what runs, not how it reads)."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(body, list) and body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree, include_attributes=False).encode()


def _inputs(root: Path | None) -> list[tuple[str, Path]]:
    """(name as in a source checkout, path) of every input file, sorted by name."""
    package, data = (root / "mjfinger", root / "mjfinger" / "data") if root else (PACKAGE_DIR, DATA_DIR)
    models, experiments = (root / "models", root / "experiments") if root else (MODELS_DIR, EXPERIMENTS_DIR)
    own = [(f"mjfinger/{p.relative_to(package).as_posix()}", p) for p in package.rglob("*.py")
           if models not in p.parents and experiments not in p.parents]  # a wheel holds both inside the package
    files = own + [(f"mjfinger/data/{p.name}", p) for p in data.glob("*.toml")]
    files += [(f"models/{p.name}", p) for ext in ("xml", "json") for p in models.glob(f"*.{ext}")]
    files += [(f"experiments/{p.relative_to(experiments).as_posix()}", p) for ext in ("py", "toml", "csv", "mot")
              for p in experiments.rglob(f"*.{ext}")]
    return sorted((n, p) for n, p in files if "__pycache__" not in p.parts and p.is_file())


def _digest_cache_file() -> Path:
    return cache_dir() / "code-digests.json"


def _cached_digests(items: list[tuple[str, bytes]]) -> list[str]:
    """sha256 of _code_digest of each module's text, through a content-addressed cache in
    the user's cache folder (the same bytes always give the same digest; parsing every
    module costs a second of each batch's start-up). An unreadable or unwritable cache is
    simply not used."""
    path = _digest_cache_file()
    try:
        cache = json.loads(path.read_text())
        if not isinstance(cache, dict):
            cache = {}
    except (OSError, ValueError):
        cache = {}
    out, fresh = [], {}
    for _name, data in items:
        key = hashlib.sha256(data).hexdigest()
        value = cache.get(key)
        if not (isinstance(value, str) and len(value) == 64):
            value = hashlib.sha256(_code_digest(data.decode())).hexdigest()
        fresh[key] = value
        out.append(value)
    if fresh != cache:
        with contextlib.suppress(OSError):
            path.parent.mkdir(parents=True, exist_ok=True)
            write_file_atomic(path, json.dumps(fresh) + "\n")  # only the current modules: the cache stays small
    return out


def file_digests(paths) -> dict[str, str]:
    """{resolved path: sha256 of its bytes} of a user's input files (a batch's sweep,
    experiment chain and trajectory: a resume refuses when one changed)."""
    out = {}
    for p in paths:
        p = Path(p).resolve()
        with contextlib.suppress(OSError):
            out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def inputs_hash(root: Path | None = None) -> str:
    """sha256 over the code and data that decide a generated doc's numbers (module doc),
    of this package or of the source checkout at `root`."""
    files = [(name, p.suffix, p.read_bytes()) for name, p in _inputs(root)]
    digests = iter(_cached_digests([(name, data) for name, suffix, data in files if suffix == ".py"]))
    h = hashlib.sha256()
    for name, suffix, data in files:
        h.update(name.encode() + b"\0" + (next(digests).encode() if suffix == ".py" else data) + b"\0")
    return h.hexdigest()


def body(text: str) -> str:
    """A generated doc's text without its provenance line (what the generator built)."""
    return re.sub(r"^<!-- generated: \{.*\} -->\n", "", text, count=1, flags=re.M)


def provenance(path: Path) -> dict | None:
    """The provenance of a generated doc (its first `<!-- generated: {...} -->` line), or None."""
    try:
        m = PROVENANCE.search(Path(path).read_text())
    except OSError:
        return None
    return json.loads(m.group(1)) if m else None


def stale(root: Path = REPO) -> dict[str, str]:
    """The generated docs that are missing, lack provenance or were made from other
    inputs than the current ones: {doc: why}."""
    current = inputs_hash(None if root == REPO else root)
    out = {}
    for doc in GENERATED:
        prov = provenance(root / doc)
        if prov is None:
            out[doc] = "no provenance line" if (root / doc).exists() else "missing"
        elif prov.get("inputs_sha256") != current:
            out[doc] = f"made from inputs {str(prov.get('inputs_sha256'))[:12]}, the current ones are {current[:12]}"
    return out


def repo_doc(doc: str) -> Path:
    """The source checkout's path of a generated doc (an installed package has none: give --out)."""
    return source_root(f"--write without --out ({doc})") / doc


def parser(prog: str, description: str) -> argparse.ArgumentParser:
    """The argument parser of a doc generator: --write, --out (its own options added by the caller)."""
    ap = ArgumentParser(prog=prog, description=description)
    ap.add_argument("--write", action="store_true", help="write the doc and its figures (default: print the markdown)")
    ap.add_argument("--out", metavar="FILE.md", help="where --write writes (default: the doc in this source checkout)")
    return ap


def run(argv: Sequence[str] | None, ap: argparse.ArgumentParser, doc: str, command: str,
        build: Callable[[argparse.Namespace, Path | None], str], *, refuse_write: Callable[[argparse.Namespace], str | None]
        = lambda a: None) -> int:
    """Parse argv, build the doc (build(args, figure_dir) -> markdown; figure_dir is None
    when not writing, else a fresh folder for its figures) and print or write it.
    Returns the exit status; a UserError is one `error:` line, exit 2."""
    outputs_outlive_their_reader()  # `python -m mjfinger.scorecard --readings | head -1`: no traceback
    try:
        args = ap.parse_args(argv)
        if args.write and (why := refuse_write(args)):
            raise UserError(why)
        if getattr(args, "out", None) and not args.write:  # it would print the report and write nothing
            raise UserError(f"--out {args.out}: a report is written only with --write; add it, or drop --out for stdout")
        if not args.write:
            print(build(args, None))
            return 0
        out = Path(args.out) if args.out else repo_doc(doc)
        _check_writable(out)
        _check_ours(out)
        t0 = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix=".figures-", dir=out.parent) as tmp:
            text = build(args, Path(tmp))
            # a report of its own (--out) names its figures after itself: two reports in one
            # folder never share (and overwrite) a figure; the repo's docs keep their names
            own = bool(args.out) and out.name != Path(doc).name
            figures = {f: out.parent / (f"{out.stem}.{f.name}" if own else f.name) for f in sorted(Path(tmp).iterdir())}
            for f, target in figures.items():
                _check_writable(target)
                _check_ours(out, target)
                text = text.replace(f"]({f.name})", f"]({target.name})")
            write(out, text, command, time.perf_counter() - t0)
            for f, target in figures.items():
                os.replace(f, target)
        print(f"wrote {out}" + "".join(f", {target}" for target in figures.values()), file=sys.stderr)
        return 0
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code


def _check_writable(path: Path) -> None:
    if path.is_symlink():
        raise UserError(f"{path}: is a symbolic link; mjfinger does not write through links")
    if path.exists() and not path.is_file():
        raise UserError(f"{path}: exists and is not a file")
    if not path.parent.is_dir():
        raise UserError(f"{path.parent}: no such folder")


def _is_generated(path: Path) -> bool:
    """Whether `path` is a report this module wrote: its provenance line near the top."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            return any(line.startswith("<!-- generated: ") for line in itertools.islice(fh, 3))
    except OSError:
        return False


def _check_ours(out: Path, figure: Path | None = None) -> None:
    """A report goes to a .md file, and replaces only a report written here; its figure
    replaces a file beside it only when the report it goes with is one (a rerun's own):
    never a user's file."""
    if figure is None:
        if out.suffix.lower() != ".md":
            raise UserError(f"--out {out}: expected a file ending .md (a Markdown report)")
        if out.exists() and not _is_generated(out):
            raise UserError(f"--out {out}: exists and is not a report mjfinger generated; move it away or choose another path")
    elif figure.exists() and not (out.exists() and _is_generated(out)):
        raise UserError(f"--out {out}: its figure {figure} would replace a file mjfinger did not write; move it away")


def write(path: Path, text: str, command: str, seconds: float) -> None:
    """The doc with its provenance line after the title, atomically (never through a link)."""
    prov = {"command": command, "mjfinger": __version__, "date": datetime.date.today().isoformat(),
            "inputs_sha256": inputs_hash(), "seconds": round(seconds, 1)}
    lines = body(text).split("\n")
    head = 1 if lines and lines[0].startswith("# ") else 0
    lines.insert(head, f"<!-- generated: {json.dumps(prov)} -->")
    write_file_atomic(path, "\n".join(lines).rstrip("\n") + "\n")


def doc_names() -> dict[str, str]:
    """{short name: doc}: reproduction -> docs/reproduction.md, ..."""
    return {Path(doc).stem: doc for doc in GENERATED}


def add_docs_arguments(ap: argparse.ArgumentParser) -> None:
    """The arguments of `mjfinger docs` / `python -m mjfinger.docgen`."""
    ap.add_argument("names", nargs="*", metavar="NAME", help=f"{' | '.join(doc_names())} | all (default: every doc)")
    ap.add_argument("--write", action="store_true", help="regenerate the named docs (no name: the stale ones)")


def docs_command(args: argparse.Namespace, prog: str = "mjfinger docs") -> int:
    """`mjfinger docs [NAME ...|all] [--write]`: list the generated docs with their state
    (exit 3 if one of them is stale), or regenerate the named ones in order (--write;
    `all` = every doc; no name = the stale ones). The sensitivity report reruns its
    4096-case batch first (the longest part). Raises UserError."""
    names = doc_names()
    repo_doc("docs")
    for n in args.names:
        if n != "all" and n not in names:
            raise UserError(f"{prog}: unknown doc {n!r}; expected one of {', '.join(names)} or all")
    explicit = "all" in args.names
    chosen = list(GENERATED) if explicit or not args.names else [names[n] for n in args.names]
    out_of_date = stale()
    if not args.write:
        for doc in chosen:
            why = out_of_date.get(doc)
            prov = provenance(REPO / doc) or {}
            print(f"{doc}: " + (f"stale ({why}); regenerate with `{GENERATED[doc]}`" if why else
                                f"current (made {prov.get('date')} by `{prov.get('command')}`)"))
        return 3 if any(d in out_of_date for d in chosen) else 0
    todo = chosen if args.names else [d for d in GENERATED if d in out_of_date]
    for doc in [d for d in GENERATED if d in todo]:  # in dependency order
        if doc != "docs/sensitivity.md":
            _sh(GENERATED[doc])
            continue
        # the batch goes to a fresh folder of its own (a results/sobol a user keeps is never touched)
        (REPO / "results").mkdir(exist_ok=True)
        batch = Path(tempfile.mkdtemp(prefix="docs-sobol-", dir=REPO / "results"))
        try:
            _sh(SENSITIVITY_BATCH.replace("results/sobol", shlex.quote(str(batch / "sobol"))))
            _sh(GENERATED[doc].replace("results/sobol", shlex.quote(str(batch / "sobol"))))
        finally:
            shutil.rmtree(batch, ignore_errors=True)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m mjfinger.docgen`: the same as `mjfinger docs`."""
    ap = ArgumentParser(prog="python -m mjfinger.docgen", description="the generated docs: which are stale; --write regenerates them")
    add_docs_arguments(ap)
    try:
        return docs_command(ap.parse_args(argv), prog=ap.prog)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code


def _sh(command: str) -> None:
    print(f"docgen: {command}", file=sys.stderr, flush=True)
    argv = shlex.split(command)
    argv[0] = sys.executable if argv[0] == "python" else argv[0]
    if argv[0] == "mjfinger":
        argv = [sys.executable, "-m", "mjfinger", *argv[1:]]
    if subprocess.run(argv, cwd=REPO).returncode != 0:
        raise UserError(f"docgen: `{command}` failed")


if __name__ == "__main__":
    sys.exit(main())
