"""Case files of fiber beds that fall onto a floor, for the benchmarks of large beds.

Fibers of 20 elements (20 mm long, r = 0.5 mm, the resin of cases/impact.toml: E_b = 7.9e9 Pa,
contact E = 1e8 Pa) stand upright on a 3 mm grid in a cylinder, in layers 24 mm apart, each
tilted at random by up to 5 degrees (so that none touches another), and fall at 0.5 m/s onto the
floor under gravity: contacts start where the lowest layer lands (at 4 ms from the default
gap of 2 mm).
"""
import math
import random
from pathlib import Path


def falling_bed_case(path: Path, duration: float, fibers: int, layers: int,
                     container_radius: float, output_dir: str, gap: float = 0.002) -> int:
    """Writes the case; returns its element count. gap: m from the floor to the lowest fiber
    ends. Raises ValueError when `layers` of the cylinder's grid cannot hold `fibers`."""
    rng = random.Random(1)
    lines = [
        "[run]", f"duration = {duration!r}", f"output_interval = {duration!r}",
        "gravity = [0.0, 0.0, -9.81]",
        "[integrator]", 'method = "imex"',
        "[materials.resin]", "density = 1180.0", "youngs_modulus = 1e8", "bond_modulus = 7.9e9",
        "poisson_ratio = 0.3", "restitution = 0.5", "friction = 0.3", "bond_damping = 0.1",
        "[[planes]]", 'name = "floor"', "point = [0.0, 0.0, 0.0]", "normal = [0.0, 0.0, 1.0]",
        'material = "resin"',
        "[[cylinders]]", 'name = "wall"', "point = [0.0, 0.0, 0.0]", "axis = [0.0, 0.0, 1.0]",
        f"radius = {container_radius!r}", 'material = "resin"',
    ]
    length, radius, pitch, elements = 0.02, 5e-4, 3e-3, 20
    reach = container_radius - 0.0035  # the tilted fibers' tops stay clear of the wall
    span = int(reach / pitch) + 1
    count = 0
    for layer in range(layers):
        for i in range(-span, span + 1):
            for j in range(-span, span + 1):
                if count == fibers:
                    break
                x, y = i * pitch, j * pitch
                if math.hypot(x, y) > reach:
                    continue
                tilt, turn = math.radians(rng.uniform(0, 5)), rng.uniform(0, 2 * math.pi)
                dx = 0.5 * length * math.sin(tilt) * math.cos(turn)
                dy = 0.5 * length * math.sin(tilt) * math.sin(turn)
                dz = 0.5 * length * math.cos(tilt)
                z = gap + layer * (length + 0.004) + 0.5 * length
                lines += [
                    "[[fibers]]", 'material = "resin"', f"radius = {radius}",
                    f"start = [{x - dx!r}, {y - dy!r}, {z - dz!r}]",
                    f"end = [{x + dx!r}, {y + dy!r}, {z + dz!r}]",
                    f"elements = {elements}", "velocity = [0.0, 0.0, -0.5]",
                ]
                count += 1
    if count < fibers:
        raise ValueError(f"{layers} layers in a cylinder of radius {container_radius} m hold "
                         f"{count} fibers, not {fibers}")
    lines += ["[output]", f'dir = "{output_dir}"']
    path.write_text("\n".join(lines) + "\n")
    return fibers * elements
