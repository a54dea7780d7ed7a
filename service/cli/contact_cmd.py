"""``shm contact``: static wheel–crossing contact patches (docs/spec/interfaces.md)."""

from __future__ import annotations

from service.cli._crossing_args import add_crossing_options, crossing_surface


def configure(parser) -> None:
    add_crossing_options(parser)
    parser.add_argument("--x-m", type=float, required=True, help="wheel position along the crossing, m from the TP")
    parser.add_argument("--lateral-mm", type=float, default=0.0,
                        help="lateral offset from the centred wheel (taping line at y=+32.5 mm), mm")
    parser.add_argument("--load-kn", type=float, required=True, help="vertical wheel force, kN")


def run(args) -> int:
    import json

    from sim.contact.static import static_contact

    surface = crossing_surface(args)
    result = static_contact(surface, x_m=args.x_m, lateral_mm=args.lateral_mm, load_kn=args.load_kn)
    doc = result.to_dict()
    doc["crossing_id"] = surface.crossing_id
    if args.json:
        print(json.dumps(doc))
        return 0
    print(f"{surface.crossing_id}: wheel at x = {args.x_m} m, lateral {args.lateral_mm} mm, "
          f"load {args.load_kn} kN; wheel height {result.wheel_z_mm:.4f} mm")
    header = f"{'rail':5} {'y mm':>8} {'z mm':>8} {'approach mm':>12} {'N kN':>8} {'k N/m':>10} " \
             f"{'a x b mm':>14} {'p0 MPa':>8} {'angle deg':>9}"
    print(header)
    for p in result.patches:
        print(f"{p.rail:5} {p.y_mm:8.2f} {p.z_mm:8.3f} {p.approach_mm:12.5f} {p.normal_force_kN:8.2f} "
              f"{p.stiffness_N_per_m:10.3e} {p.semi_axes_mm[0]:6.2f} x {p.semi_axes_mm[1]:5.2f} "
              f"{p.peak_pressure_MPa:8.0f} {p.contact_angle_deg:9.2f}")
    return 0
