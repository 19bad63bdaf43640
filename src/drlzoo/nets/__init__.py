"""Small network heads shared by the agents."""

from drlzoo.nets.actors import (
    DeterministicActor,
    SquashedGaussianActor,
    StateDependentSquashedActor,
)
from drlzoo.nets.critics import DiscreteQNetwork, QEnsemble, dueling_aggregate, mlp_torso
from drlzoo.nets.dynamics import DynamicsEnsemble
from drlzoo.nets.mlp import mlp
from drlzoo.nets.naf import NAFNetwork

__all__ = [
    "DeterministicActor",
    "DiscreteQNetwork",
    "DynamicsEnsemble",
    "NAFNetwork",
    "QEnsemble",
    "SquashedGaussianActor",
    "StateDependentSquashedActor",
    "dueling_aggregate",
    "mlp",
    "mlp_torso",
]
