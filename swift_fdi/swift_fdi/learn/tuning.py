"""Bayesian optimisation of the SVM's kernel scale sigma and box constraint C (paper Sec. 3.3).

As MATLAB's ``bayesopt`` in ``fitcsvm(..., 'OptimizeHyperparameters', {'KernelScale',
'BoxConstraint'})``: a Gaussian-process model of the 10-fold cross-validation loss over
log10 sigma and log10 C, each in [-3, 3] (MATLAB's default range, 1e-3 .. 1e3) unless told,
30 evaluations, expected improvement. The paper's own optima (sigma 4.5e-4 and 2.5e-5, C up to
about 1400) lie outside that range, so its reproduction searches :data:`PAPER_BOUNDS`.
We use the ``bayesian-optimization`` package (GP with a Matern 5/2 kernel, seeded). With
``groups`` the folds are whole flights, the honest objective (a random split lets the SVM
score by memorising neighbouring samples of the same flight).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
import math
import warnings

from bayes_opt import BayesianOptimization, acquisition
import numpy as np
from sklearn.exceptions import ConvergenceWarning
from tqdm.auto import tqdm

from swift_fdi.learn.svm import kfold_loss

#: log10 bounds of (sigma, C): MATLAB's default range, what the monitors' training searches.
DEFAULT_BOUNDS = ((-3.0, 3.0), (-3.0, 3.0))
#: The range that holds the paper's optima, what ``swift-fdi reproduce`` searches.
PAPER_BOUNDS = ((-5.0, 3.0), (-3.0, 4.0))
N_EVALUATIONS = 30
N_RANDOM_STARTS = 4


@dataclass
class TuneResult:
    """Best ``sigma``, ``C`` and their CV ``loss``; ``history`` one dict per evaluation
    (``log10_sigma``, ``log10_C``, ``loss``, ``best_loss`` so far) in evaluation order."""

    sigma: float
    C: float
    loss: float
    history: list[dict] = field(default_factory=list)
    grouped: bool = False
    bounds: tuple = DEFAULT_BOUNDS  # log10 (sigma, C) ranges searched

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return asdict(self)


def tune(
    X: np.ndarray,
    y: np.ndarray,
    groups: np.ndarray | None = None,
    n_evaluations: int = N_EVALUATIONS,
    n_splits: int = 10,
    seed: int = 0,
    n_jobs: int | None = None,
    progress: bool = True,
    label: str = 'tuning',
    bounds: tuple = DEFAULT_BOUNDS,
) -> TuneResult:
    """Minimise the ``n_splits``-fold CV loss over (log10 sigma, log10 C) in ``n_evaluations``
    evaluations (sigma = C = 1 first, then up to 4 random), with a progress bar.
    Deterministic per seed."""
    if n_evaluations < 1:
        raise ValueError(f'n_evaluations must be >= 1, got {n_evaluations}')
    history: list[dict] = []
    bar = tqdm(total=n_evaluations, desc=label, disable=not progress, leave=False)

    def objective(log10_sigma: float, log10_C: float) -> float:
        loss = kfold_loss(X, y, 10.0**log10_sigma, 10.0**log10_C, groups, n_splits, seed, n_jobs)
        best = min([loss] + [h['loss'] for h in history])
        history.append(
            {'log10_sigma': log10_sigma, 'log10_C': log10_C, 'loss': loss, 'best_loss': best}
        )
        bar.update()
        bar.set_postfix(best=f'{best:.4g}')
        return -loss

    optimiser = BayesianOptimization(
        objective,
        {'log10_sigma': bounds[0], 'log10_C': bounds[1]},
        acquisition_function=acquisition.ExpectedImprovement(xi=0.01),
        random_state=seed,
        verbose=0,
        allow_duplicate_points=True,
    )
    # MATLAB's defaults (sigma = C = 1) are probed first, so tuning never ends worse in CV
    # loss than the untuned model; then random starts, then expected improvement.
    optimiser.probe({'log10_sigma': 0.0, 'log10_C': 0.0}, lazy=True)
    n_random = min(N_RANDOM_STARTS, n_evaluations - 1)
    try:
        optimiser.maximize(init_points=n_random, n_iter=n_evaluations - 1 - n_random)
    finally:
        bar.close()
    best = min(history, key=lambda h: h['loss'])
    return TuneResult(
        sigma=float(10.0 ** best['log10_sigma']),
        C=float(10.0 ** best['log10_C']),
        loss=best['loss'],
        history=history,
        grouped=groups is not None,
        bounds=bounds,
    )


def objective_surface(result: TuneResult, n: int = 60) -> tuple[np.ndarray, ...]:
    """A GP fitted to the evaluations, on an ``n`` x ``n`` grid of (log10 sigma, log10 C):
    ``(log10_sigma, log10_C, predicted loss)``, the objective model of the paper's Fig. 14a."""
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import Matern, WhiteKernel

    pts = np.array([[h['log10_sigma'], h['log10_C']] for h in result.history])
    loss = np.array([h['loss'] for h in result.history])
    gp = GaussianProcessRegressor(
        Matern(length_scale=[1.0, 1.0], nu=2.5) + WhiteKernel(1e-4),
        normalize_y=True,
        random_state=0,
    )
    if len(pts) > 1 and np.ptp(loss) > 0:
        with warnings.catch_warnings():  # a flat or tiny history makes the GP fit complain
            warnings.simplefilter('ignore', ConvergenceWarning)
            gp.fit(pts, loss)
    (s_lo, s_hi), (c_lo, c_hi) = result.bounds
    gs, gc = np.meshgrid(np.linspace(s_lo, s_hi, n), np.linspace(c_lo, c_hi, n))
    if len(pts) > 1 and np.ptp(loss) > 0:
        z = gp.predict(np.column_stack([gs.ravel(), gc.ravel()])).reshape(gs.shape)
    else:
        z = np.full(gs.shape, loss[0] if len(loss) else math.nan)
    return gs, gc, z
