"""The repository keeps its promises to a reader: every test file is where pytest looks (pyproject's testpaths), and
every file and test that the README and docs/ name exists. ROS-free; reads files only."""

import re
import subprocess
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FILE = re.compile(r"(?<![\w./-])((?:[\w-]+/)*[\w-]+\.(?:py|yaml|eds|xml|sh|md|png|toml|lock))(?![\w/])")
# files that the tools write into each bag, named as what a run produces
PRODUCED = {"metadata.yaml", "report.md"}
TEST = re.compile(r"(?<![\w./-])(test_\w+)(?![\w./])")


def tracked_files() -> list[str]:
    return subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()


def documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_every_test_file_is_in_the_testpaths():
    testpaths = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]["testpaths"]
    files = [f for f in tracked_files() if Path(f).name.startswith("test_") and f.endswith(".py")]
    assert files
    outside = [f for f in files if not any(Path(f).is_relative_to(path) for path in testpaths)]
    assert not outside, f"test files pytest never collects (not under {testpaths}): {outside}"


def named_file_exists(name: str, files: set[str], basenames: set[str]) -> bool:
    """A path from the repository root, a module named as <package>/<module> (merging_core/pose.py for
    merging_core/merging_core/pose.py), or a bare file name of a tracked file."""
    if "/" not in name:
        return name in basenames or name in PRODUCED
    package, _, rest = name.partition("/")
    return name in files or f"{package}/{package}/{rest}" in files or any(f.endswith("/" + name) for f in files)


def test_every_file_and_test_the_documents_name_exists():
    files = set(tracked_files())
    basenames = {Path(f).name for f in files}
    tests = set()
    for f in files:
        if Path(f).name.startswith("test_") and f.endswith(".py"):
            tests |= set(re.findall(r"^def (test_\w+)", (ROOT / f).read_text(), re.M)) | {Path(f).stem}
    missing = []
    for document in documents():
        text = document.read_text()
        missing += [
            f"{document.name}: {name}" for name in FILE.findall(text) if not named_file_exists(name, files, basenames)
        ]
        missing += [f"{document.name}: {name}" for name in TEST.findall(text) if name not in tests]
    assert not missing, f"named in the documents but not in the repository: {sorted(set(missing))}"


README_LINES = 150  # a screen or two: the rest is in docs/


def test_the_readme_fits_on_a_screen_and_links_every_document():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= README_LINES, f"README.md: {len(readme.splitlines())} lines > {README_LINES}"
    unlinked = [d.name for d in sorted((ROOT / "docs").glob("*.md")) if f"(docs/{d.name})" not in readme]
    assert not unlinked, f"docs/ documents the README does not link: {unlinked}"
