"""Lab 7's test rig: a synthetic gearbox whose parameters the learner fits, not reads.

A :class:`Rig` draws its true parameters from a seeded generator, uniformly within
:data:`RANGES` (Table 1 inside each range; the ranges of ``analysis/identify_coverage.py``),
and keeps them to itself: its ``repr`` shows the seed only, :meth:`Rig.measure` returns the
record its sensors give (:func:`gtsctl.identify.design.synthesize`: 16-bit encoders, torque
noise) and :meth:`Rig.run_batch` runs a closed loop on it with the plant's parameter rows
blanked out.  An instructor hands each student another seed.  The checks of lab 7
(:mod:`gtsctl.labs.checks`) read the truth through :func:`truth_of`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gtsctl.params import TABLE1, GearboxParams

__all__ = ["RANGES", "KNOWN", "Rig", "truth_of"]

RANGES = {"J_l": (0.4, 0.6), "alpha_r": (0.0007, 0.0015), "alpha_l": (0.0014, 0.003), "F_c": (0.45, 0.65),
          "F_s": (1.3, 1.7)}
"""The unknown parameters of the rig and the ranges its truth is drawn from (uniformly) [SI units]."""
KNOWN = "the other parameters: Table 1 (the motor's and the gears' data sheets)"
"""What the learner is told about the parameters the rig does not hide."""


class Rig:
    """A synthetic physical gearbox with Stribeck friction and hidden parameters.

    Parameters
    ----------
    seed : int
        Seed of the generator that draws the parameters of :data:`RANGES` (and of the
        sensors' noise); the others are Table 1's.

    See Also
    --------
    gtsctl.identify.design.synthesize : the record it gives.
    gtsctl.identify.fit.fit_record : how the learner finds its parameters.

    Examples
    --------
    >>> rig = Rig(seed=3)
    >>> rig
    Rig(seed=3): a physical gearbox with Stribeck friction; unknown: J_l, alpha_r, alpha_l, F_c, F_s
    >>> truth_of(rig) == truth_of(Rig(seed=3)), truth_of(rig) == truth_of(Rig(seed=4))
    (True, False)
    """

    plant = "physical"
    friction = "stribeck"

    def __init__(self, seed: int = 0) -> None:
        self.seed = int(seed)
        rng = np.random.default_rng([20, self.seed])
        self._truth = TABLE1.replace(**{name: float(rng.uniform(lo, hi)) for name, (lo, hi) in RANGES.items()})

    def __repr__(self) -> str:
        return (f"Rig(seed={self.seed}): a {self.plant} gearbox with {self.friction.capitalize()} friction; "
                f"unknown: {', '.join(RANGES)}")

    def measure(self, t, tau, **sensors):
        """The record of the rig driven by the torque command (t [s], tau [N m]), from rest.

        Parameters
        ----------
        t, tau : array_like
            The excitation (:func:`gtsctl.identify.design.excitation`).
        **sensors
            ``counts``, ``torque_noise`` as :func:`~gtsctl.identify.design.synthesize`.

        Returns
        -------
        gtsctl.identify.record.Record
            Measured theta_l and theta_m (quantized), the applied torque.

        See Also
        --------
        gtsctl.identify.design.synthesize

        Examples
        --------
        >>> from gtsctl.identify import excitation
        >>> rec = Rig(seed=3).measure(*excitation("chirp", t_final=0.1))
        >>> rec.outputs, rec.n
        (('theta_l', 'theta_m'), 101)
        """
        from gtsctl.identify.design import synthesize

        return synthesize(t, tau, self._truth, plant=self.plant, friction=self.friction,
                          rng=np.random.default_rng([21, self.seed]), **sensors)

    def run_batch(self, loop, **options):
        """``gtsctl.run_batch(loop, params=[the rig's parameters], **options)``, the parameter rows blanked.

        The loop's controller is what it was designed on (``loop.design_params``); its plant
        is the rig (plant kind and friction as the loop's: give ``FastClosedLoop('physical',
        friction='stribeck', ...)``).

        Parameters
        ----------
        loop : gtsctl.FastClosedLoop
            The closed loop to try on the rig.
        **options
            Keywords of :func:`gtsctl.simulation.batch.run_batch` (``x0``, ``r``, ``t_final``,
            ``t_eval``, ...).

        Returns
        -------
        gtsctl.simulation.batch.BatchResult
            One run; ``plant_rows`` NaN (the rig does not tell).

        Raises
        ------
        GtsctlInputError
            The loop's plant is not the rig's (physical, Stribeck friction).

        See Also
        --------
        gtsctl.simulation.batch.run_batch

        Examples
        --------
        >>> import gtsctl
        >>> res = Rig(seed=3).run_batch(gtsctl.FastClosedLoop("physical", friction="stribeck"))
        >>> res.n_runs, bool(np.isnan(res.plant_rows).all())
        (1, True)
        """
        from gtsctl.errors import GtsctlInputError
        from gtsctl.simulation.batch import run_batch

        if getattr(loop, "plant", None) != self.plant or getattr(loop, "friction", None) != self.friction:
            raise GtsctlInputError(f"the rig is a {self.plant} plant with {self.friction} friction; try "
                                   f"FastClosedLoop({self.plant!r}, friction={self.friction!r}, design_params=...) on it")
        res = run_batch(loop, params=[self._truth], **options)
        return dataclasses.replace(res, plant_rows=np.full_like(res.plant_rows, np.nan))


def truth_of(rig: Rig) -> GearboxParams:
    """The rig's true parameters (for the checks of lab 7; a lab does not print them).

    Parameters
    ----------
    rig : Rig

    Returns
    -------
    GearboxParams

    See Also
    --------
    Rig

    Examples
    --------
    >>> lo, hi = RANGES["alpha_r"]
    >>> bool(lo <= truth_of(Rig(seed=1)).alpha_r <= hi)
    True
    """
    return rig._truth
