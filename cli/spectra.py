"""``trispec-process spectra``: friction from the spectral cameras (train, predict).

``spectra train CAMPAIGN OUT [CAMPAIGN OUT ...] -o MODEL`` fits a classifier of the
Table 5.3 class (and a regression of ``cof_half_slip``) from the spectral features of
the valid curves of processed campaigns, evaluates it by cross-validation grouped by
night, and writes MODEL (JSON) plus ``MODEL`` with ``.eval.json`` / ``.eval.md``.
``spectra predict CAMPAIGN OUT --model MODEL`` applies it to every spectral frame and
writes ``OUT/spectral_friction.csv``, ``OUT/spectral.kmz`` and ``OUT/spectral_model.json``
(the model's provenance and evaluation, for the report).

Exit status: 0 done, 2 unusable input (no classifier.csv, no spectral video, a model
file that is not a trispec model...).  Heavy imports are inside the commands.
"""

from __future__ import annotations

import json
from pathlib import Path

import click


@click.group()
def spectra():
    """Friction from the spectral cameras: train a model, predict along the track."""


def _fail(exc) -> None:
    click.echo(f"error: {exc}", err=True)
    raise SystemExit(2)


def _eval_markdown(model) -> str:
    ev, pv = model.evaluation, model.provenance
    lines = ["# Spectral friction model: evaluation", "",
             f"- trained with {pv.get('software')} (scikit-learn {pv.get('scikit_learn')}) "
             f"at {pv.get('trained_utc')}",
             f"- campaigns: {', '.join(pv.get('campaigns', []))}",
             f"- curves: {pv.get('n_curves')} (nights: {', '.join(pv.get('nights', []))}; "
             f"{pv.get('curves_without_features')} valid curves without spectral features)",
             f"- features: {len(model.features)} ({model.features[0]} .. {model.features[-1]})",
             ""]
    if not ev.get("possible"):
        lines += [f"No evaluation: {ev.get('reason')}.", ""]
        return "\n".join(lines) + "\n"
    lines += [f"Scheme: {ev['scheme']} ({ev['n_nights']} nights); every score is out of "
              "fold: no curve of a test night was in training.", "",
              "| | balanced accuracy | Brier |", "| --- | --- | --- |",
              f"| model | {ev['balanced_accuracy']:.3f} | {ev['brier']:.3f} |",
              f"| majority class | {ev['baseline_majority']['balanced_accuracy']:.3f} | |",
              f"| class priors | {ev['baseline_prior']['expected_balanced_accuracy']:.3f} "
              f"| {ev['baseline_prior']['brier']:.3f} |", "",
              f"Permutation test: p = {ev['permutation']['p_value']:.3f} "
              f"({ev['permutation']['n']} label permutations); "
              + ("**at chance level**: the spectra do not separate the classes on these "
                 "nights." if ev["chance_level"] else "better than chance."), "",
              "Confusion matrix (rows measured, columns predicted):", "",
              "| | low | medium | high |", "| --- | --- | --- | --- |"]
    for name, row in zip(("low", "medium", "high"), ev["confusion_matrix"], strict=True):
        lines.append(f"| {name} | " + " | ".join(str(v) for v in row) + " |")
    lines += ["", "Reliability of the top probability:", "",
              "| bin | n | mean confidence | accuracy |", "| --- | --- | --- | --- |"]
    for b in ev["reliability"]:
        mc = "" if b["mean_confidence"] is None else f"{b['mean_confidence']:.2f}"
        ac = "" if b["accuracy"] is None else f"{b['accuracy']:.2f}"
        lines.append(f"| {b['lo']:.2f}-{b['hi']:.2f} | {b['n']} | {mc} | {ac} |")
    c = ev["cof_half_slip"]
    if c["mae"] is not None:
        lines += ["", f"cof_half_slip regression: MAE {c['mae']:.4f} against "
                      f"{c['mae_baseline_mean']:.4f} for the training mean ({c['n']} curves)."]
    return "\n".join(lines) + "\n"


@spectra.command()
@click.argument("pairs", nargs=-1, required=True, type=click.Path(file_okay=False,
                                                                   path_type=Path))
@click.option("-o", "--model", "model_path", required=True,
              type=click.Path(dir_okay=False, path_type=Path), help="Model file to write.")
@click.option("--permutations", type=click.IntRange(0, 10000), default=50, show_default=True,
              help="Label permutations of the chance-level test.")
@click.option("--no-cache", is_flag=True,
              help="Decode only the curves' frames and keep no feature cache in OUT.")
def train(pairs, model_path, permutations, no_cache):
    """Fit and evaluate a model from processed campaigns: CAMPAIGN OUT [CAMPAIGN OUT ...]."""
    from ..atomic import atomic_write_text
    from ..pipeline import spectral as sp

    if len(pairs) % 2:
        raise click.UsageError("give CAMPAIGN OUT pairs (an even number of paths).")
    pp = [(pairs[i], pairs[i + 1]) for i in range(0, len(pairs), 2)]
    for camp, _ in pp:
        if Path(model_path).resolve().is_relative_to(Path(camp).resolve()):
            raise click.UsageError(f"the model file {model_path} lies inside the campaign "
                                   f"{camp}; nothing is written into a campaign.")
    notes = []
    try:
        ds = sp.training_set(pp, notes=notes, use_cache=not no_cache)
        model = sp.fit_model(ds, [c for c, _ in pp], n_permutations=permutations)
    except (sp.SpectralError, OSError, ValueError) as exc:
        _fail(exc)
    for n in notes:
        click.echo(f"note: {n}", err=True)
    sp.save_model(model, model_path)
    stem = Path(str(model_path).removesuffix(".json"))
    atomic_write_text(Path(f"{stem}.eval.json"),
                      json.dumps(model.evaluation, indent=1) + "\n")
    atomic_write_text(Path(f"{stem}.eval.md"), _eval_markdown(model))
    ev = model.evaluation
    if ev.get("possible"):
        click.echo(f"{ev['n_curves']} curves, {ev['n_nights']} nights: balanced accuracy "
                   f"{ev['balanced_accuracy']:.3f} (majority "
                   f"{ev['baseline_majority']['balanced_accuracy']:.3f}, chance "
                   f"{ev['chance_balanced_accuracy']:.3f}), permutation p = "
                   f"{ev['permutation']['p_value']}"
                   + (": AT CHANCE LEVEL" if ev["chance_level"] else "") + f" -> {model_path}")
    else:
        click.echo(f"not evaluated: {ev.get('reason')} -> {model_path}")


@spectra.command()
@click.argument("campaign", type=click.Path(file_okay=False, path_type=Path))
@click.argument("out_dir", metavar="OUT", type=click.Path(file_okay=False, path_type=Path))
@click.option("--model", "model_path", required=True,
              type=click.Path(dir_okay=False, exists=True, path_type=Path))
def predict(campaign, out_dir, model_path):
    """Predict the friction class of every spectral frame of CAMPAIGN into OUT."""
    from ..atomic import atomic_write_text
    from ..pipeline import spectral as sp
    from ..reports.spectral import write_spectral_csv, write_spectral_kmz

    if Path(out_dir).resolve().is_relative_to(Path(campaign).resolve()):
        raise click.UsageError(f"OUT {out_dir} lies inside the campaign {campaign}.")
    notes = []
    try:
        model = sp.load_model(model_path)
        pred = sp.predict_campaign(campaign, out_dir, model, notes)
    except (sp.SpectralError, OSError, ValueError) as exc:
        _fail(exc)
    for n in notes:
        click.echo(f"note: {n}", err=True)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    write_spectral_csv(Path(out_dir) / "spectral_friction.csv", pred)
    write_spectral_kmz(Path(out_dir) / "spectral.kmz", pred,
                       f"model {model_path.name}, {model.provenance.get('software', '')}")
    # what the report needs to show the model's scores beside the prediction
    atomic_write_text(Path(out_dir) / "spectral_model.json", json.dumps(
        {"model": str(model_path), "features": model.features,
         "provenance": model.provenance, "evaluation": model.evaluation}, indent=1) + "\n")
    counts = pred["predicted_class"].astype(str).replace("", "none").value_counts().to_dict()
    click.echo(f"{len(pred)} frames predicted {counts} -> {out_dir}/spectral_friction.csv, "
               "spectral.kmz")
