"""Independent verifiers: Lemma 2.1, delay margins, simulation."""

from .lemma21 import tolerable_bound as tolerable_bound

__all__ = ["tolerable_bound"]
