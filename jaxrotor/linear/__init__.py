"""Linear analysis of a machine about its static equilibrium: modes, Campbell diagrams and the
unbalance response (:mod:`.modal`), API 684 margins and amplification factors (:mod:`.api684`),
and how long a run's transient lasts (:mod:`.settling`)."""

from jaxrotor._lazy import submodules

__getattr__ = submodules(__name__)
