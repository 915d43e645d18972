"""Friction of the simulated pushing box: a seeded random field along the track, a factor per
repetition and the Stribeck curve (:mod:`kinodyn.data.simulator` integrates it).

A trial's friction coefficients are the surface's ``(mu_s, mu_k)`` (``SURFACES``) times a factor
that varies along the track and between repetitions::

    phi(x) = r (1 + sum_j a_j sin(2 pi x / lambda_j + theta_j)),   clipped to >= 0.3

with ``x`` the box's displacement from its start (m), ``r ~ N(1, sigma_r^2)`` one draw per trial
(the same surface is never quite the same twice: ``sigma_r = 0.08``), ``J = 4`` components of
wavelength ``lambda_j ~ U(5, 40) mm``, phase ``theta_j ~ U(0, 2 pi)`` and amplitude
``a_j = sigma_x sqrt(2 / J) |z_j|``, ``z_j ~ N(0, 1)``, so that the field's standard deviation
along the track is ``sigma_x`` on average (``friction_spatial``: 0.04 in the pushing dataset,
0.12 in the explanation benchmark's robot; rough patches and smooth ones a few
centimetres apart). The numbers are chosen, not measured (the authors' surfaces never were):
plausible magnitudes for paper, felt, cork and sandpaper under a cardboard box.

Sliding friction follows a Stribeck curve (velocity weakening at low speed, the origin of
stick-slip on real surfaces)::

    mu(v) = mu_k + (mu_s - mu_k) exp(-(v / v_s)^2),    v_s = 0.5 mm/s (chosen; 2 mm/s in the
                                                       explanation benchmark's robot)

so a box that has just broken away feels ``mu_s`` and, once faster than a few ``v_s``, ``mu_k``.
With ``mu_s == mu_k`` the curve is flat; with ``sigma_r = sigma_x = 0`` the field is 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_COMPONENTS = 4
WAVELENGTH_RANGE_M: tuple[float, float] = (0.005, 0.040)
MIN_FACTOR = 0.3


@dataclass(frozen=True)
class FrictionField:
    """Per-trial field parameters: ``repetition`` ``(N,)``; ``amplitude``, ``wavenumber``
    (rad/m), ``phase`` ``(N, J)``."""

    repetition: np.ndarray
    amplitude: np.ndarray
    wavenumber: np.ndarray
    phase: np.ndarray

    def factor(self, displacement: np.ndarray) -> np.ndarray:
        """``phi(x)`` ``(N,)`` of the boxes' displacements ``(N,)`` (m)."""
        waves = np.sin(self.wavenumber * displacement[:, None] + self.phase)
        total = 1.0 + (self.amplitude * waves).sum(axis=1)
        return np.maximum(self.repetition * total, MIN_FACTOR)


def draw_field(rng: np.random.Generator, spatial: float, repetition: float) -> np.ndarray:
    """One trial's field as a flat ``(1 + 3 J,)`` array: repetition factor, amplitudes,
    wavenumbers, phases (drawn in that order whatever ``spatial`` and ``repetition`` are)."""
    factor = 1.0 + repetition * rng.standard_normal()
    amplitude = spatial * np.sqrt(2.0 / N_COMPONENTS) * np.abs(rng.standard_normal(N_COMPONENTS))
    wavelength = rng.uniform(*WAVELENGTH_RANGE_M, size=N_COMPONENTS)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=N_COMPONENTS)
    return np.concatenate([[factor], amplitude, 2.0 * np.pi / wavelength, phase])


def stack_fields(flat: np.ndarray) -> FrictionField:
    """:class:`FrictionField` of ``(N, 1 + 3 J)`` rows of :func:`draw_field`."""
    j = N_COMPONENTS
    return FrictionField(repetition=flat[:, 0], amplitude=flat[:, 1:1 + j],
                         wavenumber=flat[:, 1 + j:1 + 2 * j], phase=flat[:, 1 + 2 * j:])


def stribeck(speed: np.ndarray, mu_s: np.ndarray, mu_k: np.ndarray,
             stribeck_speed: float) -> np.ndarray:
    """``mu(v)`` ``(N,)`` of the sliding speeds ``(N,)`` (m/s); see the module docstring."""
    if stribeck_speed <= 0.0:
        return mu_k
    return mu_k + (mu_s - mu_k) * np.exp(-np.square(speed / stribeck_speed))
