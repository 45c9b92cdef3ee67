"""``quadarm bench``: per-stage cost of the closed-loop tick against bare MuJoCo stepping."""

from __future__ import annotations

import json
from dataclasses import dataclass


@dataclass(frozen=True)
class BenchCmd:
    """Time the closed-loop tick stage by stage, standing and walking (payload estimator on),
    in the realistic world (sensors and base-state estimator timed as stages) and the oracle one,
    beside bare `mj_step` of the same model in the same run, and the GRF step beside the bare
    DAQP call and quadprog. Reports the machine and its load average: on a shared machine,
    read the ratios (measured in one run), not the absolute times."""

    robot: str = "hyq-hyarm"
    """robot: a name of `quadarm robots` (hyq-hyarm, b1-z1, anymal-kinova, BASE+ARM) or .toml"""
    json: bool = False
    """print the measurements as one JSON object (stand, walk, grf, machine)"""
    ticks: int = 2000
    """measured ticks per scenario (after the warm-up; the walk's starts after the crawl does)"""
    world: str = "realistic"
    """world: realistic (base-state estimator on real sensors, the default) or oracle"""
    oracle: bool = True
    """with the realistic world, measure the oracle world too (the JSON's `oracle`)"""

    def run(self) -> int:
        from quadarm.bench import print_table, run_bench

        result = run_bench(self.robot, self.ticks, world=self.world, oracle=self.oracle)
        if self.json:
            print(json.dumps(result, indent=2))
        else:
            print_table(result)
        return 0
