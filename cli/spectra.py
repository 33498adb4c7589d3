"""``trispec-process spectra``: friction from the spectral cameras (train, predict).

``spectra train CAMPAIGN OUT [CAMPAIGN OUT ...] -o MODEL`` fits a classifier of the
Table 5.3 class (and a regression of ``cof_half_slip``) from the spectral features of
the valid curves of processed campaigns, evaluates it by cross-validation grouped by
night, and writes MODEL (JSON) plus ``MODEL`` with ``.eval.json`` / ``.eval.md``.
``spectra predict CAMPAIGN OUT --model MODEL`` applies it to every spectral frame and
writes ``OUT/spectral_friction.csv``, ``OUT/spectral.kmz`` and ``OUT/spectral_model.json``
(the model's provenance and evaluation, for the report).

Exit status: 0 done, 2 unusable input (no classifier.csv, no spectral video, a model
file that is not a trispec model, an OUT or model path inside a campaign, an OUT not
made from its CAMPAIGN, a CAMPAIGN OUT pair given twice, a model path that would
overwrite a pipeline output...).  Heavy imports are inside the commands.

Safety decisions: every path written (model, its ``.eval.json``/``.eval.md``, OUT, the
feature cache ``OUT/spectral/cache``, the prediction outputs) is checked, symbolic
links resolved, to lie outside every CAMPAIGN given.  Files are written atomically, the
model file last, so an interrupted ``train`` leaves no model (or the previous one).
``train`` checks that each OUT belongs to its CAMPAIGN (``OUT/manifest.json``: sizes of
the recorded input files, SHA-256 of those up to 1 MiB), refusing an OUT without a
manifest unless ``--no-check``.  ``predict`` with a model at chance level or not
evaluated prints a WARNING and writes it into the KMZ description and
``spectral_model.json`` (key ``warning``).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import click


@click.group()
def spectra():
    """Friction from the spectral cameras: train a model, predict along the track."""


def _fail(exc) -> None:
    click.echo(f"error: {exc}", err=True)
    raise SystemExit(2)


#: names the pipeline writes into OUT: a model path with one of them is refused
PIPELINE_OUTPUTS = frozenset({"classifier.csv", "runs.csv", "provenance.json",
                              "manifest.json", "rheology.csv", "predictions.csv",
                              "spectral_friction.csv", "spectral_model.json", "run.json"})
_PIPELINE_SUFFIXES = (".kmz", ".kml")


def _check_model_path(model_path: Path) -> None:
    """Refuse a model path named like a pipeline output, or an existing file that is
    not a spectral model (it would be overwritten).
    """
    name = Path(model_path).name.lower()
    if name in PIPELINE_OUTPUTS or name.endswith(_PIPELINE_SUFFIXES):
        _fail(f"the model file {model_path} has the name of a pipeline output; choose "
              "another name (e.g. spectral_model_v1.json).")
    p = Path(model_path)
    if p.is_dir():
        _fail(f"the model file {model_path} is a directory.")
    if p.exists():
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
            ok = isinstance(doc, dict) and doc.get("format") == "trispec-spectral-model"
        except (OSError, UnicodeDecodeError, ValueError):
            ok = False
        if not ok:
            _fail(f"{model_path} exists and is not a trispec spectral model; refusing to "
                  "overwrite it.")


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
              _perm_line(ev), "",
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


def _perm_line(ev) -> str:
    perm = ev.get("permutation") or {}
    if perm.get("p_value") is None:
        return ("Permutation test: not tested (no label permutations): the model is "
                "**not shown better than chance**.")
    return (f"Permutation test: p = {perm['p_value']:.3f} ({perm['n']} label "
            "permutations); " + ("**at chance level**: the spectra do not separate the "
                                 "classes on these nights." if ev["chance_level"]
                                 else "better than chance."))


@spectra.command()
@click.argument("pairs", nargs=-1, required=True, type=click.Path(file_okay=False,
                                                                   path_type=Path))
@click.option("-o", "--model", "model_path", required=True,
              type=click.Path(dir_okay=False, path_type=Path), help="Model file to write.")
@click.option("--permutations", type=click.IntRange(0, 10000), default=50, show_default=True,
              help="Label permutations of the chance-level test.")
@click.option("--no-cache", is_flag=True,
              help="Decode only the curves' frames and keep no feature cache in OUT.")
@click.option("--no-check", is_flag=True,
              help="Train even where OUT has no manifest.json to check that it was made "
                   "from CAMPAIGN (a mismatching manifest is always refused).")
def train(pairs, model_path, permutations, no_cache, no_check):
    """Fit and evaluate a model from processed campaigns: CAMPAIGN OUT [CAMPAIGN OUT ...]."""
    from ..atomic import atomic_write_text
    from ..pipeline import spectral as sp

    if len(pairs) % 2:
        raise click.UsageError("give CAMPAIGN OUT pairs (an even number of paths).")
    pp = [(pairs[i], pairs[i + 1]) for i in range(0, len(pairs), 2)]
    seen = {}
    for camp, out in pp:
        k = (Path(camp).resolve(), Path(out).resolve())
        if k in seen:
            _fail(f"the pair {camp} {out} is given twice (as {seen[k][0]} {seen[k][1]}); "
                  "its curves would count twice.")
        seen[k] = (camp, out)
    stem = Path(re.sub(r"\.json$", "", str(model_path)))
    eval_json, eval_md = Path(f"{stem}.eval.json"), Path(f"{stem}.eval.md")
    camps = [c for c, _ in pp]
    notes = []
    try:
        for what, path in (("the model file", model_path), ("the evaluation", eval_json),
                           ("the evaluation", eval_md)):
            sp.refuse_inside(path, camps, what)
        for _camp, out in pp:
            sp.refuse_inside(out, camps, "the output folder (feature cache)")
            if not no_cache:
                sp.refuse_inside(Path(out) / "spectral" / "cache", camps, "the feature cache")
        _check_model_path(model_path)
        for camp, out in pp:
            sp.check_out_matches(camp, out, require_manifest=not no_check, notes=notes)
        ds = sp.training_set(pp, notes=notes, use_cache=not no_cache)
        model = sp.fit_model(ds, camps, n_permutations=permutations)
    except (sp.SpectralError, OSError, ValueError) as exc:
        _fail(exc)
    if 0 < permutations < 19:
        notes.append(f"with {permutations} permutations the p-value cannot fall below "
                     "0.05 (1 / (1 + permutations)): the model cannot be shown better "
                     "than chance; use at least 19")
    for n in notes:
        click.echo(f"note: {n}", err=True)
    # evaluation first, the model last: an interrupted train leaves no new model
    atomic_write_text(eval_json, json.dumps(model.evaluation, indent=1) + "\n")
    atomic_write_text(eval_md, _eval_markdown(model))
    sp.save_model(model, model_path)
    ev = model.evaluation
    if ev.get("possible"):
        p = ev["permutation"]["p_value"]
        click.echo(f"{ev['n_curves']} curves, {ev['n_nights']} nights: balanced accuracy "
                   f"{ev['balanced_accuracy']:.3f} (majority "
                   f"{ev['baseline_majority']['balanced_accuracy']:.3f}, chance "
                   f"{ev['chance_balanced_accuracy']:.3f}), permutation p = "
                   + ("not tested" if p is None else f"{p:.3f}")
                   + (": AT CHANCE LEVEL" if ev["chance_level"] and p is not None else "")
                   + f" -> {model_path}")
    else:
        click.echo(f"not evaluated: {ev.get('reason')} -> {model_path}")
    warn = sp.model_warning(model)
    if warn:
        click.echo(f"WARNING: {warn}.", err=True)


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

    out = Path(out_dir)
    targets = {n: out / n for n in ("spectral_friction.csv", "spectral.kmz",
                                    "spectral_model.json")}
    notes = []
    try:
        sp.refuse_inside(out, [campaign], "OUT")
        for p in [out / "spectral" / "cache", *targets.values()]:
            sp.refuse_inside(p, [campaign], "the output")
        model = sp.load_model(model_path)
        warn = sp.model_warning(model)
        if warn:
            click.echo(f"WARNING: {warn}; its predictions are not known to mean anything "
                       f"({model_path}).", err=True)
        pred = sp.predict_campaign(campaign, out_dir, model, notes)
    except (sp.SpectralError, OSError, ValueError) as exc:
        _fail(exc)
    for n in notes:
        click.echo(f"note: {n}", err=True)
    out.mkdir(parents=True, exist_ok=True)
    note = f"model {model_path.name}, {model.provenance.get('software', '')}"
    if warn:
        note = f"WARNING: {warn}. {note}"
    write_spectral_csv(targets["spectral_friction.csv"], pred)
    write_spectral_kmz(targets["spectral.kmz"], pred, note)
    # what the report needs to show the model's scores beside the prediction
    atomic_write_text(targets["spectral_model.json"], json.dumps(
        {"model": str(model_path), "warning": warn, "features": model.features,
         "provenance": model.provenance, "evaluation": model.evaluation}, indent=1) + "\n")
    counts = pred["predicted_class"].astype(str).replace("", "none").value_counts().to_dict()
    click.echo(f"{len(pred)} frames predicted {counts} -> {out_dir}/spectral_friction.csv, "
               "spectral.kmz")
    click.echo("the report shows them after the next `trispec-process run` into this OUT "
               "(the runs are not processed again)")
