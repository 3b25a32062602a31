"""Wall time of ``jaxrotor.gradients.sensitivity.sensitivities`` call after call at three design
points of one objective (the paper's case, damper on B, notebook 04's objective): the first call
compiles, the others should not.

    python benchmarks/sensitivity_calls.py
"""

from __future__ import annotations

import time


def main() -> None:
    import jaxrotor

    jaxrotor.runtime.setup()
    from jaxrotor.gradients import sensitivity as S

    p = jaxrotor.paper_parameters(sfd_location="B")
    obj = S.make_objective(p, k_largest=3, transient_seconds=0.05, min_record=0.2)
    points = {
        "paper": p,
        "clearance 90 um": jaxrotor.replace(p, "damper.radial_clearance", 9e-5),
        "viscosity 0.03 Pa s": jaxrotor.replace(p, "damper.viscosity", 0.03),
    }
    for name, q in points.items():
        start = time.perf_counter()
        sens = S.sensitivities(obj, q, check=False)
        took = time.perf_counter() - start
        grads = ", ".join(f"{k} {v:.4e}" for k, v in sens.gradient.items())
        print(f"{name}: {took:.2f} s (J = {sens.value:.4e} m; {grads})")


if __name__ == "__main__":
    main()
