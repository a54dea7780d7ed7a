"""``shm geometry``: crossing surface, cross-sections and the kinematic wheel trajectory (docs/spec/interfaces.md)."""

from __future__ import annotations

from service.cli._crossing_args import add_crossing_options, crossing_surface


def configure(parser) -> None:
    add_crossing_options(parser)
    parser.add_argument("--lateral-mm", type=float, default=0.0,
                        help="lateral offset from the centred wheel (taping line at y=+32.5 mm), mm")
    parser.add_argument("--load-kn", type=float, default=None,
                        help="static wheel load for the transition region, kN (default: 49.05, a 10 t axle)")
    parser.add_argument("--plot", metavar="DIR", help="write matplotlib figures (PNG) into DIR (default: no figures)")


def run(args) -> int:
    import json

    from sim.contact import build_contact_table
    from sim.geometry.kinematics import DEFAULT_LOAD_KN, kinematic_trajectory

    surface = crossing_surface(args)
    table = build_contact_table(surface)
    load = DEFAULT_LOAD_KN if args.load_kn is None else args.load_kn
    trajectory = kinematic_trajectory(table, args.lateral_mm, load_kn=load)
    doc = {"crossing_id": surface.crossing_id, "kind": surface.kind}
    doc.update(trajectory.to_dict())
    doc["plain_rail_rise_mm"] = round(table.meta["plain_rail_rise_mm"], 4)
    if args.plot:
        from sim.geometry.plots import write_figures

        doc["figures"] = [str(p) for p in write_figures(surface, table, trajectory, args.plot)]
    if args.json:
        print(json.dumps(doc))
        return 0
    tr = doc["transition_region_m"]
    print(f"{surface.crossing_id} ({surface.kind}), lateral offset {args.lateral_mm} mm, static load {load:.2f} kN")
    print(f"  transition region: {tr[0]:.3f} - {tr[1]:.3f} m" if tr else "  transition region: none (no nose contact)")
    print(f"  max wheel drop: {doc['max_wheel_drop_mm']:.3f} mm at x = {doc['max_wheel_drop_x_m']:.3f} m")
    for path in doc.get("figures", []):
        print(f"  figure: {path}")
    return 0
