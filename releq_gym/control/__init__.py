"""The paper's Sections III-IV: inversion primitives and motion algorithms (no Gymnasium here).

* :mod:`.frequencies` -- Definition 4 (``alpha``, ``beta``, ``calA``), ``lambda(Z)``, Remark 6's tolerance;
* :mod:`.transform` -- Lemma 3 (``F_Q`` and its inverse);
* :mod:`.speed_inversion` -- Proposition 7; :mod:`.configuration_inversion` -- Proposition 8;
* :mod:`.change_speed` -- Proposition 10 (a generator driving a plant);
* :mod:`.speed_control` -- Proposition 11 and the continuous-time reference simulation;
* :mod:`.regime` -- the regime of Propositions 10 and 11 (``eps``, a start near the relative
  equilibrium), :class:`RegimeWarning`;
* :mod:`.signals`, :mod:`.matrix_exponential`, :mod:`.system_data` -- analytic controls and the
  closed-form exponentials they are built from.
"""

from .change_speed import (
    ChangeSpeedResult,
    Segment,
    change_speed,
    change_speed_steps,
    errors,
    run,
)
from .configuration_inversion import ConfigurationInversion, configuration_inversion
from .frequencies import DEFAULT_SPAN_TOL, ForcingFrequencies, forcing_frequencies, lambda_of_Z
from .matrix_exponential import SpectralExponential, exponential_moments
from .regime import EPS_REGIME, RegimeWarning
from .signals import AnalyticSignal, SampleGrid, TrigSeries
from .speed_control import OdePlant, SpeedControlResult, Trajectory, speed_control
from .speed_inversion import SpeedInversion, decompose_eta, speed_inversion
from .system_data import SystemData, system_data
from .transform import F_Q, F_Q_inverse

__all__ = [
    "DEFAULT_SPAN_TOL",
    "EPS_REGIME",
    "AnalyticSignal",
    "ChangeSpeedResult",
    "ConfigurationInversion",
    "F_Q",
    "F_Q_inverse",
    "ForcingFrequencies",
    "OdePlant",
    "RegimeWarning",
    "SampleGrid",
    "Segment",
    "SpectralExponential",
    "SpeedControlResult",
    "SpeedInversion",
    "SystemData",
    "Trajectory",
    "TrigSeries",
    "change_speed",
    "change_speed_steps",
    "configuration_inversion",
    "decompose_eta",
    "errors",
    "exponential_moments",
    "forcing_frequencies",
    "lambda_of_Z",
    "run",
    "speed_control",
    "speed_inversion",
    "system_data",
]
