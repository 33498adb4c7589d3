"""Rheology of the layer on the rail from measured traction curves (thesis chapter 6).

The friction model of ``trispec.model`` is inverted for the layer that a measured
traction curve implies; the forward model of a layer is ``trispec.model.layer``:

* **BL** (section 6.2.1, Table 6.2): ``f = f_C (2/pi) arctan(pi S / (2 S_ep))``, the
  boundary-layer friction of Eq. 3.29 with all the load on the asperities
  (``F_C = F_N``), fitted for ``f_C`` and ``S_ep``.
* **Eyring** (sections 4.3.1.2 and 6.2.2, Table 6.3): full-film EHL friction
  (Eq. 3.22-3.25) with frictional heating (Eq. 3.34-3.41, App. C/D), fitted for the
  Eyring stress ``tau_0``, the Roelands indices ``z`` and ``S_0``; the tangent method
  (Eq. 4.1-4.4) gives the starting values.
* **Maxwell-Eyring** (section 6.2.3, Table 6.4): the same with a viscoelastic layer
  (Eq. 6.2, 6.14, 6.17; App. H analytic stress field) for the shear modulus ``G'``,
  started from App. J.

Modules
-------
``prepare``
    One side of a curve binned on slip (:class:`PreparedCurve`).
``estimates``
    Tangent method, initial slope, App. J ``G'``: the starting values.
``result``
    :class:`InversionResult` and the status of each parameter.
``select``
    The model choice (BIC, :func:`eyring_misfit`).
``batch``
    The full-film model of many curves with its implicit Jacobian, and its batched
    Levenberg-Marquardt.
``invert``
    The fits: one curve (:func:`invert_curve`, the per-curve reference), many
    (:func:`invert_many`), a class (:func:`fit_class`).
``stage``
    Which curves of a campaign are inverted and the table (:func:`rheology_table`).

The generic solvers are ``trispec.pipeline.lsq``; the layer physics and the
predictions on other wheels and temperatures (``trispec.model.layer``,
``trispec.model.scaling``) are re-exported here for one release.

Identifiability
---------------
One traction curve at one load and speed sees the layer through three combinations:
the plateau stress (``tau_0``), the viscosity-to-film ratio that sets where the curve
bends (``ln(eta(p_m) / h_c)``), and how fast friction falls as the contact heats
(``d ln eta / dT`` at ``p_m``, which ``S_0`` sets).  The inlet viscosity ``eta_0`` and
``z`` enter only through these, so ``eta_0`` is *fixed* (default 0.6 Pa s, Table 6.3
L1 / Table 6.4 Ref) and reported as such; ``z`` is fitted conditional on it.  Every
fitted parameter carries a standard error and a status (``result``).

Model choice
------------
Per curve (``select``): BIC and AICc of every fit, which parameters sit at a bound
and which the data identify (95 % interval from the covariance inside the bounds;
for ``G'`` also the profile likelihood at the Eyring limit); a model with a
parameter at a bound is not chosen while a model without one is admissible;
Maxwell-Eyring is fitted only where the score test of ``G'`` at the Eyring limit
(``invert.maxwell_screen``) or an Eyring fit at a bound says the curve can identify
``G'``, and chosen only where ``G'`` is identified.  The reason, with every
criterion, is in ``InversionResult.reason`` and ``.criteria``.

Bulk
----
:func:`invert_many` fits BL, Eyring and Maxwell-Eyring each in one batched
Levenberg-Marquardt over all curves.  The Eyring and Maxwell-Eyring fits run on
``batch.FullFilmBatch``: ``model.layer.ehl_cof`` point for point, with what does not
depend on the fitted parameters (operating points, heating coefficient, the contact,
made once per load) computed once, the heating fixed point (App. D) solved only where
not yet converged and warm-started from the previous step, and the Jacobian implicit
(``dF*/dtheta = F_theta / (1 - c F_T)``) in closed form, so that an iteration costs
one fixed-point solve; the Maxwell-Eyring field of App. H is tabulated
(``model.viscoelastic.eyring_ellipse_friction_table``), the fits are warm-started
from the Eyring ones and run only where the score test says the curve can identify
``G'``.  With a ``mapper`` the curves are inverted in parts on other processes (the
answers are those of one batch); :func:`fit_class` starts from the per-curve fits.

Field curves
------------
Slips below :data:`MIN_SLIP_PCT` are left out by default (the force filter shapes the
start of a measured curve, see :func:`prepare_curve`).  A single field curve pins
``tau_0`` to some 15-30 %; :func:`fit_class` fits one rheology to all curves of a class
(the ``class/low`` row of ``rheology.csv``).

Units: SI inside; ``slip_pct`` (field creepage, per cent) and ``speed_kmh`` at the
edges; ``S_ep`` is reported in per cent of the slide-to-roll ratio (``s_ep_pct``,
as Table 6.2).
"""

from trispec.model.layer import (
    DEFAULT_INLET_TEMPERATURE,
    DEFAULT_VISCOSITY,
    MODELS,
    LayerRheology,
    MeasuringContact,
    RheologyError,
    bl_cof,
    contact_from_radii,
    ehl_cof,
    full_size_contact,
    inlet_viscosity_at,
    layer_cof,
    measuring_contact,
    mixed_cof,
)
from trispec.model.scaling import (
    TABLE_5_1,
    TemperatureSensitivity,
    predict_traction_curve,
    temperature_sensitivity,
    wheel_scale_curves,
)

from ..lsq import ar1_inflation, batched_least_squares
from .estimates import (
    TangentResult,
    eyring_tangent,
    initial_slope_per_pct,
    shear_stress_and_rate,
    z_from_apparent_viscosity,
)
from .invert import (
    BL_NAMES,
    BOUNDS,
    CHOICES,
    EYRING_NAMES,
    MAXWELL_MAX_SHEAR_MODULUS,
    MAXWELL_NAMES,
    fit_bl,
    fit_bl_batch,
    fit_class,
    fit_eyring,
    fit_eyring_batch,
    fit_maxwell_batch,
    invert_curve,
    invert_many,
    maxwell_screen,
)
from .prepare import MIN_SLIP_PCT, PreparedCurve, prepare_curve
from .result import IDENTIFIED_REL_SE, InversionResult
from .select import (
    MAXWELL_MIN_BIC_GAIN,
    MISFIT_RMS_RATIO,
    MISFIT_RUNS_Z,
    aicc,
    choose_model,
    eyring_misfit,
    runs_z,
    shear_modulus_profile,
    within_noise,
)
from .stage import (
    STAGE_COLUMNS,
    STAGE_PARAMETERS,
    read_curve_tsv,
    result_row,
    rheology_stage,
    rheology_table,
    tsv_curve_loader,
)

__all__ = [
    # layer physics (trispec.model.layer)
    "DEFAULT_INLET_TEMPERATURE",
    "DEFAULT_VISCOSITY",
    "MODELS",
    "LayerRheology",
    "MeasuringContact",
    "RheologyError",
    "bl_cof",
    "contact_from_radii",
    "ehl_cof",
    "full_size_contact",
    "inlet_viscosity_at",
    "layer_cof",
    "measuring_contact",
    "mixed_cof",
    # predictions (trispec.model.scaling)
    "TABLE_5_1",
    "TemperatureSensitivity",
    "predict_traction_curve",
    "temperature_sensitivity",
    "wheel_scale_curves",
    # solvers (trispec.pipeline.lsq)
    "ar1_inflation",
    "batched_least_squares",
    # prepare
    "MIN_SLIP_PCT",
    "PreparedCurve",
    "prepare_curve",
    # estimates
    "TangentResult",
    "eyring_tangent",
    "initial_slope_per_pct",
    "shear_stress_and_rate",
    "z_from_apparent_viscosity",
    # result
    "IDENTIFIED_REL_SE",
    "InversionResult",
    # select
    "MAXWELL_MIN_BIC_GAIN",
    "MISFIT_RMS_RATIO",
    "MISFIT_RUNS_Z",
    "aicc",
    "choose_model",
    "eyring_misfit",
    "runs_z",
    "shear_modulus_profile",
    "within_noise",
    # invert
    "BL_NAMES",
    "BOUNDS",
    "CHOICES",
    "EYRING_NAMES",
    "MAXWELL_MAX_SHEAR_MODULUS",
    "MAXWELL_NAMES",
    "fit_bl",
    "fit_bl_batch",
    "fit_class",
    "fit_eyring",
    "fit_eyring_batch",
    "fit_maxwell_batch",
    "invert_curve",
    "invert_many",
    "maxwell_screen",
    # stage
    "STAGE_COLUMNS",
    "STAGE_PARAMETERS",
    "read_curve_tsv",
    "result_row",
    "rheology_stage",
    "rheology_table",
    "tsv_curve_loader",
]
