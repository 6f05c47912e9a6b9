"""Write requirements/lock-cuda.txt: exact pins for the CUDA wheels torch pulls in on Linux.

`requirements/lock.txt` is frozen on a CPU machine, where torch is the CPU build and needs no
CUDA wheels, so the GPU image would otherwise resolve them freshly on every build. This walks
torch's dependency closure for the image's platform (CPython 3.11, manylinux x86_64) from the
wheels' published metadata (PEP 658 `.metadata` files, or the METADATA member read out of the
remote wheel with HTTP range requests where a wheel has none), without downloading any wheel,
and pins every package that lock.txt does not already pin.

    python scripts/lock_cuda.py --index https://<your PyPI simple index>/simple

It takes the newest version that satisfies a requirement; when a later requirement rules that
version out, it starts again with both requirements on that package known from the start.
"""

from __future__ import annotations

import argparse
import functools
import io
import json
import urllib.error
import urllib.request
import zipfile
from pathlib import Path

from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.tags import compatible_tags, cpython_tags
from packaging.utils import canonicalize_name, parse_wheel_filename
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "lock.txt"
OUT = ROOT / "requirements" / "lock-cuda.txt"
PYTHON = (3, 11)
GLIBC_MINOR = 35  # the image's Ubuntu 22.04 has glibc 2.35: no newer manylinux wheel installs
PLATFORMS = [f"manylinux_2_{minor}_x86_64" for minor in range(GLIBC_MINOR, 16, -1)] + [
    "manylinux2014_x86_64",
    "manylinux2010_x86_64",
    "manylinux1_x86_64",
    "linux_x86_64",
]
ENVIRONMENT = {
    "os_name": "posix",
    "sys_platform": "linux",
    "platform_system": "Linux",
    "platform_machine": "x86_64",
    "platform_python_implementation": "CPython",
    "implementation_name": "cpython",
    "python_version": "3.11",
    "python_full_version": "3.11.0",
}


def read_lock(path: Path) -> dict[str, str]:
    """name -> version of every `name==version` line."""
    pins = {}
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if "==" in line:
            name, version = line.split("==", 1)
            pins[canonicalize_name(name)] = version.strip()
    return pins


def fetch(url: str, accept: str | None = None) -> bytes:
    request = urllib.request.Request(url, headers={"Accept": accept} if accept else {})
    with urllib.request.urlopen(request, timeout=120) as response:
        return response.read()


class RemoteFile(io.RawIOBase):
    """A read-only, seekable view of a file behind a URL, read with HTTP range requests."""

    def __init__(self, url: str) -> None:
        self.url = url
        request = urllib.request.Request(url, method="HEAD")
        with urllib.request.urlopen(request, timeout=120) as response:
            self.size = int(response.headers["Content-Length"])
        self.position = 0

    def seekable(self) -> bool:
        return True

    def readable(self) -> bool:
        return True

    def tell(self) -> int:
        return self.position

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        base = {io.SEEK_SET: 0, io.SEEK_CUR: self.position, io.SEEK_END: self.size}[whence]
        self.position = base + offset
        return self.position

    def readinto(self, buffer) -> int:
        end = min(self.position + len(buffer), self.size)
        if end <= self.position:
            return 0
        request = urllib.request.Request(
            self.url, headers={"Range": f"bytes={self.position}-{end - 1}"}
        )
        with urllib.request.urlopen(request, timeout=120) as response:
            data = response.read()
        buffer[: len(data)] = data
        self.position += len(data)
        return len(data)


@functools.cache
def wheel_metadata(url: str) -> str:
    """A wheel's METADATA: the PEP 658 file beside it, else the member inside the remote zip."""
    try:
        return fetch(url + ".metadata").decode()
    except urllib.error.HTTPError as error:
        if error.code != 404:
            raise
    with zipfile.ZipFile(io.BufferedReader(RemoteFile(url), 1 << 16)) as wheel:
        member = next(n for n in wheel.namelist() if n.endswith(".dist-info/METADATA"))
        return wheel.read(member).decode()


@functools.cache
def wheels(index: str, name: str) -> dict[Version, str]:
    """version -> URL of the best wheel for the image's platform, for each version of `name`."""
    page = json.loads(fetch(f"{index}/{name}/", "application/vnd.pypi.simple.v1+json"))
    supported = list(cpython_tags(PYTHON, platforms=PLATFORMS)) + list(
        compatible_tags(PYTHON, "cp311", PLATFORMS)
    )
    rank = {tag: i for i, tag in enumerate(supported)}
    best: dict[Version, tuple[int, str]] = {}
    for entry in page["files"]:
        filename = entry["filename"]
        if not filename.endswith(".whl") or entry.get("yanked"):
            continue
        _, version, _, tags = parse_wheel_filename(filename)
        score = min((rank[tag] for tag in tags if tag in rank), default=None)
        if score is not None and (version not in best or score < best[version][0]):
            best[version] = (score, entry["url"].split("#", 1)[0])
    return {version: url for version, (_, url) in best.items()}


def requirements(metadata: str, extras: set[str]) -> list[Requirement]:
    """The Requires-Dist entries that apply on the image's platform with these extras."""
    found = []
    for line in metadata.splitlines():
        if not line.startswith("Requires-Dist:"):
            continue
        requirement = Requirement(line.split(":", 1)[1].strip())
        marker = requirement.marker
        if marker is None or any(
            marker.evaluate({**ENVIRONMENT, "extra": extra}) for extra in extras | {""}
        ):
            found.append(requirement)
    return found


class Conflict(Exception):
    def __init__(self, name: str, specifier: SpecifierSet) -> None:
        super().__init__(f"{name}{specifier}")
        self.name = name
        self.specifier = specifier


def resolve(
    index: str, root: Requirement, locked: dict[str, str], known: dict[str, SpecifierSet]
) -> dict[str, str]:
    """name -> version for the closure of `root`, leaving out what `locked` already pins.

    `known` holds requirements met earlier, applied before the first choice of each package.
    """
    chosen: dict[str, Version] = {}
    specifiers: dict[str, SpecifierSet] = dict(known)
    extras: dict[str, set[str]] = {}
    queue = [root]
    while queue:
        requirement = queue.pop()
        name = canonicalize_name(requirement.name)
        if name in locked and name != canonicalize_name(root.name):
            if Version(locked[name]) not in requirement.specifier:
                raise SystemExit(f"{requirement} conflicts with lock.txt's {name}=={locked[name]}")
            continue
        specifiers[name] = specifiers.get(name, SpecifierSet()) & requirement.specifier
        new_extras = set(requirement.extras) - extras.get(name, set())
        if name in chosen:
            if chosen[name] not in specifiers[name]:
                raise Conflict(name, specifiers[name])
            if not new_extras:
                continue
        extras[name] = extras.get(name, set()) | set(requirement.extras)
        available = wheels(index, name)
        matching = [v for v in available if v in specifiers[name] and not v.is_prerelease]
        if not matching:
            raise SystemExit(f"no wheel for {requirement} on {PLATFORMS[0]}")
        chosen[name] = max(matching)
        queue.extend(requirements(wheel_metadata(available[chosen[name]]), extras[name]))
    return {name: str(version) for name, version in chosen.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--index", required=True, help="a PEP 691 simple index URL")
    args = parser.parse_args()
    locked = read_lock(LOCK)
    root = Requirement(f"torch=={locked['torch']}")
    known: dict[str, SpecifierSet] = {}
    while True:
        try:
            pins = resolve(args.index.rstrip("/"), root, locked, known)
            break
        except Conflict as conflict:
            if known.get(conflict.name) == conflict.specifier:
                raise SystemExit(f"cannot satisfy {conflict}") from None
            print(f"again, with {conflict} from the start")
            known[conflict.name] = conflict.specifier
    del pins["torch"]
    lines = [
        f"# What {root} needs on Linux x86_64 (CPython 3.11) beyond lock.txt: its CUDA wheels.",
        "# Written by scripts/lock_cuda.py. A constraints file: the CPU build needs none of it.",
        *(f"{name}=={version}" for name, version in sorted(pins.items())),
    ]
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {len(pins)} pins to {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
