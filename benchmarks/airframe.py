"""The default airframe's figures, and the shelter's: rotor thrust C_T rho n^2 D^4, thrust-to-weight,
the largest tank per material, the separation D (the README's airframe paragraph).

    python benchmarks/run_all.py --only airframe   # its output into benchmarks/results/airframe.txt
"""

from __future__ import annotations

import math

from aerial_print_env.config import ConfigError, load_config
from aerial_print_env.config.fleet import GRAVITY, LITRE, MATERIAL_DENSITY
from aerial_print_env.geometry.separation import separation


def main() -> None:
    for name in ("dome", "shelter"):
        cfg = load_config(name)
        f, u = cfg.fleet, cfg.fleet.uav
        parts = f.full_mass(max(f.capacity_l) * LITRE)
        print(f"{name}: r = {u.rotor_radius:g} m ({2 * u.rotor_radius / 0.0254:.1f} in), {u.max_rotor_rpm:g} rpm,"
              f" C_T {u.thrust_coefficient:g}: {u.max_rotor_thrust:.2f} N per rotor, tip Mach {u.tip_mach:.3f};"
              f" disc gap {math.sqrt(2) * u.rotor_arm - 2 * u.rotor_radius:.3f} m")
        print(f"  full tank {max(f.capacity_l):g} L {f.extruder.material}: {sum(parts.values()):.2f} kg"
              f" ({', '.join(f'{k} {v:.2f}' for k, v in parts.items())}), thrust-to-weight {f.thrust_to_weight:.3f}"
              f" (empty {4 * u.max_rotor_thrust / ((sum(parts.values()) - parts['material']) * GRAVITY):.2f})")
        dry = sum(parts.values()) - parts["material"]
        for mat, rho in MATERIAL_DENSITY.items():
            most = (4 * u.max_rotor_thrust / (f.min_thrust_to_weight * GRAVITY) - dry) / rho / LITRE
            print(f"  largest tank at thrust-to-weight {f.min_thrust_to_weight:g}, {mat} ({rho:g} kg/m^3):"
                  f" {most:.2f} L")
        # a rigid arm held vertical: the plan's slope limit phi_max plays no part in D
        print(f"  separation half span s = {u.size:.3f} m, D ({f.arm.mode} arm, {cfg.schedule.max_body_tilt_deg:g} deg"
              f" tilt) = {separation(f, 0.0, cfg.schedule.max_body_tilt_deg).distance:.3f} m")
    try:
        load_config(overrides={"fleet": {"extruder": {"material": "cementitious"}, "capacity_l": [5.0]}})
    except ConfigError as exc:
        print(f"5 L of cementitious on the default airframe: {exc}")
    four = load_config(overrides={"fleet": {"extruder": {"material": "cementitious"}}}).fleet
    print(f"4 L of cementitious on the default airframe: thrust-to-weight {four.thrust_to_weight:.3f}")


if __name__ == "__main__":
    main()
