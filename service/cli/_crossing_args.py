"""Options shared by ``shm geometry`` and ``shm contact``: which crossing to use."""

from __future__ import annotations


def add_crossing_options(parser) -> None:
    parser.add_argument("--angle", default="1:9", help="crossing angle 1:N of the designed crossing")
    parser.add_argument("--rail", default="54E1", help="rail profile of the designed crossing")
    parser.add_argument("--profiles", metavar="FILE", help="crossing-profiles/1 document (default: the designed crossing of --angle and --rail)")
    parser.add_argument("--json", action="store_true", help="print JSON only")


def crossing_surface(args):
    """The surface the options name: the document of --profiles, else the designed crossing."""
    from sim.geometry import designed_crossing, load_profiles

    if args.profiles:
        return load_profiles(args.profiles)
    return designed_crossing(angle=args.angle, rail=args.rail)
