"""mechlab from Python: a simulated KUKA LWR 4+ under joint-impedance control
opening constrained mechanisms (Lutscher & Cheng's task hierarchy).

    scene = mechlab.load_scene("scenes/door.toml", overrides={"controller.kappa": 5.0})
    summary = mechlab.run(scene)          # the `mechlab run --json` fields, as a dict
    sim = mechlab.Simulation(scene)       # stepped from Python, state as numpy arrays
    sim.step(1000); sim.q, sim.force_estimated, sim.opening, sim.summary()

With ``controller.strategy = "external"`` the caller moves q_v: ``sim.set_q_v(q_v)``.
"""

from ._mechlab import Scene, SceneError, Simulation, generate_scene, load_scene, run
from . import hierarchy

__all__ = [
    "Scene",
    "SceneError",
    "Simulation",
    "generate_scene",
    "hierarchy",
    "load_scene",
    "run",
]
