"""``python -m uact_gym.agents [--spaces] [--layouts]``: regenerate the shipped agents' model
cards and rl-zoo3 files from their ``meta.json``; ``--spaces`` also re-records each zip's
spaces as its training env's current ones (after a bounds-only change; weights untouched);
``--layouts`` records in each ``meta.json`` the observation layout of its training env
(``observation_layout``; for the envs that declare one)."""

import argparse

from uact_gym.agents import zoo


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--spaces", action="store_true", help="also rewrite the spaces recorded in the zips")
    parser.add_argument("--layouts", action="store_true",
                        help="record each training env's observation layout in its meta.json")
    parser.add_argument("--zoo", default=None, help=f"agents folder (default {zoo.ZOO_DIR})")
    args = parser.parse_args(argv)
    changed = zoo.record_layouts(args.zoo) if args.layouts else []
    changed += [p for folder in zoo.shipped_folders(args.zoo) for p in zoo.write_sidecars(folder)]
    if args.spaces:
        changed += zoo.refresh_spaces(args.zoo)
    print("\n".join(f"rewrote {p}" for p in changed) or "everything up to date")


if __name__ == "__main__":
    main()
