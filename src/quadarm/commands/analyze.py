"""``quadarm analyze …``: offline analyses."""

from __future__ import annotations

import json
from dataclasses import dataclass


@dataclass(frozen=True)
class TdeStabilityCmd:
    """Check the TDE stability condition ‖I − (M22^fl)⁻¹M̄‖ < 1 over sampled arm poses and
    payloads (0–10 kg); exits 1 if it fails anywhere."""

    samples: int = 2000
    """number of sampled (arm configuration, payload) pairs"""
    mount: str = "elbow-up"
    """arm mount"""
    seed: int = 0
    """sampling seed"""
    json: bool = False
    """print the result as JSON"""

    def run(self) -> int:
        from quadarm.analysis.tde_stability import TdeStabilityConfig, analyze

        res = analyze(TdeStabilityConfig(samples=self.samples, mount=self.mount, seed=self.seed))
        if self.json:
            print(json.dumps(res, indent=2))
        else:
            verdict = "holds" if res["condition_holds"] else "FAILS"
            print(f"M̄ = diag({', '.join(f'{v:.4g}' for v in res['m_bar'])}) kg·m²")
            print(
                f"largest norm over {res['samples']} samples "
                f"(payload 0–{res['max_payload_kg']} kg): {res['max_norm']:.4f} "
                f"({res['norm']}) → condition {verdict}"
            )
            unweighted = res["max_spectral_norm_unweighted"]
            print(f"unweighted spectral norm, for reference: {unweighted:.3f}")
        return 0 if res["condition_holds"] else 1


#: ``quadarm analyze NAME``: dispatched by :func:`quadarm.cli.main`.
ANALYSES: dict[str, type] = {"tde-stability": TdeStabilityCmd}
