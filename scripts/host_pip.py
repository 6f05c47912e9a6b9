"""The host's pip configuration, carried into an image build so that the image installs from
the same indexes as `make setup`.

`pip config list` gives the settings pip would merge here (its files and PIP_* variables).
Each local path they name (a certificate, find-links folders, file:// indexes, constraint
files; a file:// index with its parent folder, where its pages' relative links lead) is
given a place under MOUNT and listed as a read-only volume; the settings, with
those paths rewritten, go to one pip.conf in STAGING, itself mounted at MOUNT/conf.
With --no-find-links the find-links folders are left out, and every package comes from the
indexes: `make image TORCH=cuda`, where such a folder holds torch's CPU wheel (a local
`+cpu` version satisfies `torch==2.13.0` and pip prefers it to the index's CUDA build).

    python scripts/host_pip.py [--no-find-links] STAGING    # one volume (host:container:ro) a line
"""

import argparse
import configparser
import subprocess
import sys
from pathlib import Path

MOUNT = "/run/host-pip"


def settings() -> dict[str, dict[str, str]]:
    """{section: {key: value}} as pip merges them; PIP_* variables override every section."""
    listed = subprocess.run(
        [sys.executable, "-m", "pip", "config", "list"], capture_output=True, text=True
    )
    sections: dict[str, dict[str, str]] = {}
    overrides: dict[str, str] = {}
    for line in listed.stdout.splitlines() if listed.returncode == 0 else []:
        name, _, value = line.partition("=")
        section, _, key = name.rpartition(".")
        value = value.strip().strip("'\"")
        if section == ":env:":
            overrides[key] = value
        else:
            sections.setdefault(section, {})[key] = value
    sections.setdefault("global", {})
    for values in sections.values():
        values.update(overrides)
    return sections


def relocate(sections: dict[str, dict[str, str]]) -> dict[str, str]:
    """Rewrites every existing local path in the values in place; returns {host: container}."""
    places: dict[str, str] = {}
    for values in sections.values():
        for key, value in values.items():
            tokens = []
            for token in value.split():
                scheme = "file://" if token.startswith("file://") else ""
                path = Path(token.removeprefix(scheme))
                if path.is_absolute() and path.exists():
                    # A file:// index's pages link to its files by relative paths
                    # (../../files/...): its parent folder goes along.
                    carried = path.parent if scheme else path
                    place = places.setdefault(str(carried), f"{MOUNT}/p{len(places)}")
                    token = scheme + (f"{place}/{path.name}" if scheme else place)
                tokens.append(token)
            values[key] = " ".join(tokens)
    return places


def main() -> None:
    cli = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cli.add_argument("staging", type=Path)
    cli.add_argument("--no-find-links", action="store_true")
    args = cli.parse_args()
    staging = args.staging
    sections = settings()
    if args.no_find_links:
        for values in sections.values():
            values.pop("find-links", None)
    places = relocate(sections)
    parser = configparser.ConfigParser(interpolation=None)
    parser.read_dict(sections)
    staging.mkdir(parents=True, exist_ok=True)
    with open(staging / "pip.conf", "w") as file:
        parser.write(file)
    for host, place in [(str(staging), f"{MOUNT}/conf"), *places.items()]:
        print(f"{host}:{place}:ro")


if __name__ == "__main__":
    main()
