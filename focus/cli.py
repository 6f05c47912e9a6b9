"""The `focus` command: one sub-command per stage; parses arguments, then calls the package."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from focus.errors import FocusError


def _check_env(args: argparse.Namespace) -> None:
    from focus.envs.check import check_env

    card = check_env(args.env, Path(args.out), seed=args.seed)
    print(
        f"{args.env}: objects {card['object_pixels_at_reset']} px at reset, "
        f"{card['agent_steps_per_s']['random']:.1f} agent steps/s; card in {args.out}"
    )


def _assets(args: argparse.Namespace) -> None:
    from focus.envs.assets import asset_root, download_assets, missing_files
    from focus.envs.config import env_names, load_env_config

    names = args.env or [n for n in env_names() if load_env_config(n).simulator == "maniskill"]
    configs = [load_env_config(n) for n in names]
    if args.action == "download":
        fetched = download_assets(configs)
        print(f"downloaded: {', '.join(fetched) or 'nothing (all present)'}")
    missing = {c.name: missing_files(c) for c in configs}
    for name, files in missing.items():
        print(f"{name}: {'ok' if not files else 'missing ' + ', '.join(map(str, files))}")
    if any(missing.values()):
        raise FocusError(f"assets missing under {asset_root()}; run `focus assets download`")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="focus", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    check = sub.add_parser("check-env", help="env data check: shapes, masks, speed; writes a card")
    check.add_argument("env")
    check.add_argument("--out", required=True, help="directory for card.png and card.json")
    check.add_argument("--seed", type=int, default=0)
    check.set_defaults(run=_check_env)

    assets = sub.add_parser("assets", help="check or download the ManiSkill assets")
    assets.add_argument("action", choices=["check", "download"])
    assets.add_argument("--env", action="append", help="limit to this env (repeatable)")
    assets.set_defaults(run=_assets)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except FocusError as err:
        print(f"focus: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
