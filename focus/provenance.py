"""Which code produced an output: the `focus` package's location and its checkout's commit."""

from __future__ import annotations

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


def _git_dir(start: Path) -> Path | None:
    """The nearest checkout's git directory (a `.git` file points to it, as in worktrees)."""
    for folder in (start, *start.parents):
        dot_git = folder / ".git"
        if dot_git.is_dir():
            return dot_git
        if dot_git.is_file():
            return (folder / dot_git.read_text().strip().removeprefix("gitdir: ")).resolve()
    return None


def commit(git_dir: Path) -> str | None:
    """HEAD's commit, read from the git files (no git binary needed, e.g. in the container)."""
    head = (git_dir / "HEAD").read_text().strip()
    if not head.startswith("ref: "):
        return head
    ref = head.removeprefix("ref: ")
    loose = git_dir / ref
    if loose.exists():
        return loose.read_text().strip()
    packed = git_dir / "packed-refs"
    if packed.exists():
        for line in packed.read_text().splitlines():
            sha, _, name = line.partition(" ")
            if name == ref:
                return sha
    return None


def code() -> dict[str, str | None]:
    """{"package": the imported `focus` directory, "commit": its checkout's HEAD or None}."""
    git_dir = _git_dir(PACKAGE)
    return {"package": str(PACKAGE), "commit": commit(git_dir) if git_dir else None}
