"""Print and write every figure of the gesture model card (no torch needed).

    python -m hyperpalm_gesture.training.report

- leave-one-source-out for each variant run by ``loso.py`` (mean, worst source, pooled;
  temperature fitted on the other sources only), and the default's per-source table;
- the threshold sweep on those out-of-source probabilities, and the reliability diagram;
- what enrolment adds for a held-out person (``loso.py`` fits a profile on the first rows
  of each held-out source and scores the rest);
- the random 75/25 split (secondary) and the HaGRID photos, never trained on, through the
  shipped ONNX models (``GestureClassifier``, the service's path).

Reads ``build/loso/<variant>.npz`` when there (``make loso-gesture``), else the figures
committed in ``reports/loso.json``. Writes ``reports/{report.md, loso.json, metrics.json,
reliability.png, loso_sources.png, threshold.png}``.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.classifier import DEFAULT_THRESHOLD, MODELS, GestureClassifier
from hyperpalm_gesture.training.configs import CONFIGS, DEFAULT
from hyperpalm_gesture.training.data import (
    CLASSES,
    NONE,
    Dataset,
    data_root,
    full_dataset,
    load_photo_cache,
)
from hyperpalm_gesture.training.loso import logits_path, nested_temperatures, score
from hyperpalm_gesture.training.metrics import METRICS, source_scores
from hyperpalm_gesture.training.mlp import softmax

REPORT_DIR = Path(__file__).resolve().parents[2] / "reports"
GOALS = {"accuracy": 0.97, "worst_accuracy": 0.90, "rejected": 0.90, "accepted": 0.95}
THRESHOLDS = (0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95)
BINS = np.linspace(0.0, 1.0, 11)


def pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f} %"


def calibrated(
    logits: npt.NDArray[np.float64], data: Dataset, temps: dict[str, float]
) -> npt.NDArray[np.float64]:
    t = np.array([temps[str(s)] for s in data.sources])
    return softmax(logits / t[:, None])


def reliability(probs: npt.NDArray[np.float64], labels: npt.NDArray[np.int64]) -> Any:
    """Per confidence bin: rows, mean confidence, share right (6-way, None included)."""
    conf, right = probs.max(1), probs.argmax(1) == labels
    rows = []
    for lo, hi in itertools.pairwise(BINS):
        m = (conf >= lo) & (conf < hi if hi < 1 else conf <= hi)
        if m.any():
            rows.append(
                {
                    "lo": lo,
                    "hi": hi,
                    "n": int(m.sum()),
                    "confidence": float(conf[m].mean()),
                    "accuracy": float(right[m].mean()),
                }
            )
    ece = sum(r["n"] * abs(r["confidence"] - r["accuracy"]) for r in rows) / len(labels)
    return {"bins": rows, "ece": float(ece)}


def choose_threshold(sweep: dict[str, dict[str, float]]) -> float:
    """The highest threshold whose mean acceptance of true gestures meets the target: as
    many unsure frames turned into None as the acceptance target allows."""
    ok = [float(t) for t, v in sweep.items() if v["accepted"] >= GOALS["accepted"]]
    return max(ok) if ok else min(float(t) for t in sweep)


def confusion(
    probs: npt.NDArray[np.float64], labels: npt.NDArray[np.int64], threshold: float
) -> list[list[int]]:
    """Pooled 6 x 6 counts, true row, predicted column (threshold applied)."""
    top = probs.argmax(1)
    pred = np.where(probs.max(1) >= threshold, top, NONE)
    cm = np.zeros((len(CLASSES), len(CLASSES)), dtype=np.int64)
    np.add.at(cm, (labels, pred), 1)
    return [[int(v) for v in row] for row in cm.tolist()]


def threshold_sweep(probs: npt.NDArray[np.float64], data: Dataset) -> dict[str, dict[str, float]]:
    out = {}
    for t in THRESHOLDS:
        per = [
            source_scores(probs[data.sources == s], data.labels[data.sources == s], t)
            for s in sorted(set(data.sources.tolist()))
        ]
        out[f"{t:.2f}"] = {k: float(np.mean([p[k] for p in per if k in p])) for k in METRICS}
    return out


def enrolment(z: Any, data: Dataset, threshold: float) -> dict[str, Any]:
    """Base vs profile head on the held-out persons' rows after their enrol rows."""
    adapted, enrol_rows = z["adapted"], z["enrol_rows"]
    logits = z["logits"]
    per: dict[str, Any] = {}
    for s in sorted(set(data.sources.tolist())):
        m = (data.sources == s) & ~enrol_rows & np.isfinite(adapted).all(1)
        if not m.any() or len(set(data.labels[data.sources == s].tolist())) < 2:
            continue  # one-class sources: an enrolment of one shape says little
        y = data.labels[m]
        per[s] = {
            "base": source_scores(softmax(logits[m]), y, threshold),
            "enrolled": source_scores(softmax(adapted[m]), y, threshold),
            "enrol_rows": int((enrol_rows & (data.sources == s)).sum()),
        }
    summary: dict[str, Any] = {"persons": len(per)}
    for side in ("base", "enrolled"):
        for k in METRICS:
            vals = [p[side][k] for p in per.values() if k in p[side]]
            summary[f"{side}_{k}_mean"] = float(np.mean(vals))
            summary[f"{side}_{k}_worst"] = float(np.min(vals))
    return {"summary": summary, "per_person": per}


def loso_figures(data: Dataset) -> dict[str, Any]:
    """Every variant with saved out-of-source logits (else the committed figures)."""
    committed = REPORT_DIR / "loso.json"
    old = json.loads(committed.read_text()) if committed.is_file() else {}
    out: dict[str, Any] = {"variants": dict(old.get("variants", {}))}
    for name in CONFIGS:
        path = logits_path(name)
        if not path.is_file():
            continue
        with np.load(path) as z:
            logits = z["logits"]
            temps = nested_temperatures(logits, data.labels, data.sources)
            entry: dict[str, Any] = {
                "config": CONFIGS[name],
                "calibrated": score(logits, data, DEFAULT_THRESHOLD, temps=temps),
                "uncalibrated": score(logits, data, DEFAULT_THRESHOLD, calibrate=False)["summary"],
            }
            probs = calibrated(logits, data, temps)
            entry["confusion"] = confusion(probs, data.labels, DEFAULT_THRESHOLD)
            entry["threshold_sweep"] = threshold_sweep(probs, data)
            entry["reliability"] = reliability(probs, data.labels)
            entry["reliability_uncalibrated"] = reliability(softmax(logits), data.labels)
            if "adapted" in z.files and np.isfinite(z["adapted"]).any():
                entry["enrolment"] = enrolment(z, data, DEFAULT_THRESHOLD)
        out["variants"][name] = entry
    return out


def shipped_scores(data: Dataset) -> dict[str, Any]:
    """The committed ONNX models on the HaGRID photos (never trained on)."""
    hagrid = load_photo_cache(source="hagrid")
    out: dict[str, Any] = {}
    for variant, path in MODELS.items():
        clf = GestureClassifier(path)
        probs = clf.probabilities(clf.features(hagrid.points)).astype(np.float64)
        labels = clf.labels(probs.astype(np.float32))
        out[variant] = {
            "model": path.name,
            "meta_variant": clf.metadata.get("variant"),
            "temperature": clf.metadata.get("temperature"),
            "hagrid": source_scores(probs, hagrid.labels, clf.threshold),
            "hagrid_rows": [
                {
                    "file": Path(str(g)).name,
                    "true": CLASSES[int(t)].value,
                    "pred": lab.value,
                    "confidence": round(float(p.max()), 3),
                }
                for g, t, lab, p in zip(hagrid.groups, hagrid.labels, labels, probs, strict=True)
            ],
        }
    return out


def plot_reliability(entry: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot([0, 1], [0, 1], color="grey", lw=1, ls="--", label="perfect")
    for key, name in (("reliability_uncalibrated", "T = 1"), ("reliability", "temperature")):
        bins = entry[key]["bins"]
        ax.plot(
            [b["confidence"] for b in bins],
            [b["accuracy"] for b in bins],
            marker="o",
            label=f"{name} (ECE {100 * entry[key]['ece']:.1f} %)",
        )
    ax.axvline(DEFAULT_THRESHOLD, color="red", lw=0.8, ls=":")
    ax.set_xlabel("confidence (top probability)")
    ax.set_ylabel("share right (6 classes, None included)")
    ax.set_title("Reliability, leave-one-source-out")
    ax.legend(loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_sources(variants: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [n for n in ("paper", DEFAULT) if n in variants]
    per0 = variants[shown[-1]]["calibrated"]["per_source"]
    names = sorted(per0, key=lambda s: per0[s].get("accuracy", per0[s].get("rejected", 1)))
    fig, axes = plt.subplots(1, 3, figsize=(15, 9), sharey=True)
    panels = (
        (axes[0], "accuracy", "accuracy, 5 gestures"),
        (axes[1], "accepted", "true gestures accepted"),
        (axes[2], "rejected", "None rejected"),
    )
    for ax, key, title in panels:
        y = np.arange(len(names))
        for i, n in enumerate(shown):
            per = variants[n]["calibrated"]["per_source"]
            vals = [per[s].get(key, np.nan) for s in names]
            ax.barh(y + 0.4 * i, vals, height=0.4, label=n)
        ax.set_yticks(y + 0.2, [s.split("/")[0][:22] for s in names], fontsize=7)
        ax.set_xlim(0.4, 1.0)
        ax.set_title(title)
        ax.grid(axis="x", alpha=0.3)
    axes[2].legend(loc="lower right")
    fig.suptitle("Leave one source out: each source scored by a model that never saw it")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_threshold(entry: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep = entry["threshold_sweep"]
    ts = [float(t) for t in sweep]
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, name in (
        ("accepted", "true gestures accepted"),
        ("rejected", "None rejected"),
        ("accepted_correct", "accepted and right"),
    ):
        ax.plot(ts, [sweep[t][k] for t in sweep], marker="o", label=name)
    ax.set_xlabel("threshold")
    ax.set_ylabel("mean over held-out sources")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("Threshold, leave-one-source-out (calibrated)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def loso_table(variants: dict[str, Any]) -> list[str]:
    head = (
        "| variant | accuracy mean | worst (source) | accepted mean | worst | "
        "None rejected mean | worst | accepted and right mean |"
    )
    lines = [head, "|---" * 8 + "|"]
    for name, v in variants.items():
        s = v["calibrated"]["summary"]
        lines.append(
            f"| `{name}` | {pct(s['accuracy']['mean'])} | {pct(s['accuracy']['worst'])} "
            f"({s['accuracy']['worst_source']}) | {pct(s['accepted']['mean'])} | "
            f"{pct(s['accepted']['worst'])} | {pct(s['rejected']['mean'])} | "
            f"{pct(s['rejected']['worst'])} ({s['rejected']['worst_source']}) | "
            f"{pct(s['accepted_correct']['mean'])} |"
        )
    return lines


def markdown(loso: dict[str, Any], shipped: dict[str, Any], split: dict[str, Any]) -> str:
    variants = loso["variants"]
    d = variants.get(DEFAULT)
    lines = [
        "# Gesture classifier report",
        "",
        "Generated by `python -m hyperpalm_gesture.training.report`.",
        "",
    ]
    lines += [
        "## Leave one source out (headline)",
        "",
        "Each of the 43 sources is scored by a model trained on the other 42; the "
        "temperature applied to a source is fitted on the other sources' out-of-source "
        f"logits; threshold {DEFAULT_THRESHOLD:.2f}. Mean and worst are over sources.",
        "",
    ]
    lines += [*loso_table(variants), ""]
    lines += [
        "### Per class, pooled over held-out sources (accepted and right; None: rejected)",
        "",
        "| variant | " + " | ".join(c.value for c in CLASSES) + " |",
        "|---" * (1 + len(CLASSES)) + "|",
    ]
    for name, v in variants.items():
        if "confusion" in v:
            cm = np.array(v["confusion"])
            rec = [cm[k, k] / max(1, cm[k].sum()) for k in range(len(CLASSES))]
            lines.append(f"| `{name}` | " + " | ".join(pct(r) for r in rec) + " |")
    lines.append("")
    if d and "confusion" in d:
        lines += [
            f"Pooled confusion of `{DEFAULT}` (rows true, columns predicted):",
            "",
            "| | " + " | ".join(c.value for c in CLASSES) + " |",
            "|---" * (1 + len(CLASSES)) + "|",
        ]
        for k, row in enumerate(d["confusion"]):
            lines.append(f"| {CLASSES[k].value} | " + " | ".join(str(x) for x in row) + " |")
        lines.append("")
    if d:
        lines += [
            f"### `{DEFAULT}` per source",
            "",
            "| source | rows | accuracy | accepted | None rejected | T |",
            "|---|---|---|---|---|---|",
        ]
        for s, v in d["calibrated"]["per_source"].items():
            lines.append(
                f"| {s} | {v['n']} | {pct(v.get('accuracy'))} | "
                f"{pct(v.get('accepted'))} | {pct(v.get('rejected'))} | "
                f"{v['temperature']:.2f} |"
            )
        lines += [
            "",
            "### Threshold sweep (mean over sources, calibrated)",
            "",
            "| threshold | accuracy | accepted | accepted and right | None rejected |",
            "|---|---|---|---|---|",
        ]
        for t, v in d["threshold_sweep"].items():
            lines.append(
                f"| {t} | {pct(v['accuracy'])} | {pct(v['accepted'])} | "
                f"{pct(v['accepted_correct'])} | {pct(v['rejected'])} |"
            )
        lines += [
            "",
            "### Reliability (does 0.85 mean 85 %?)",
            "",
            "| confidence bin | rows | mean confidence | share right |",
            "|---|---|---|---|",
        ]
        for b in d["reliability"]["bins"]:
            lines.append(
                f"| {b['lo']:.1f}-{b['hi']:.1f} | {b['n']} | {pct(b['confidence'])} | "
                f"{pct(b['accuracy'])} |"
            )
        ece, ece0 = d["reliability"]["ece"], d["reliability_uncalibrated"]["ece"]
        lines += [
            "",
            f"Expected calibration error {pct(ece)} with the temperature, {pct(ece0)} without.",
            "",
        ]
        if "enrolment" in d:
            e = d["enrolment"]["summary"]
            lines += [
                "## Enrolment: leave one person out",
                "",
                f"{e['persons']} held-out keypoint sources (one person's logger each) "
                "with two classes or more: a profile is fitted on the first 20 % (at most "
                "30 rows) of each class, in logged order, and the rest is scored. "
                "No temperature on either side.",
                "",
                "| | accuracy mean | worst | accepted mean | worst | None rejected mean | worst |",
                "|---|---|---|---|---|---|---|",
            ]
            for side in ("base", "enrolled"):
                lines.append(
                    f"| {side} | {pct(e[f'{side}_accuracy_mean'])} | "
                    f"{pct(e[f'{side}_accuracy_worst'])} | {pct(e[f'{side}_accepted_mean'])} | "
                    f"{pct(e[f'{side}_accepted_worst'])} | {pct(e[f'{side}_rejected_mean'])} | "
                    f"{pct(e[f'{side}_rejected_worst'])} |"
                )
            lines.append("")
    lines += [
        "## Random 75/25 split (secondary: rows of the same people on both sides)",
        "",
        "| variant | accuracy | accepted | None rejected |",
        "|---|---|---|---|",
    ]
    for name, s in split.items():
        lines.append(
            f"| `{name}` | {pct(s.get('accuracy'))} | {pct(s.get('accepted'))} | "
            f"{pct(s.get('rejected'))} |"
        )
    tilt_path = REPORT_DIR / "tilt.json"
    if tilt_path.is_file():
        tilt = json.loads(tilt_path.read_text())
        lines += [
            "",
            "## Turned out of the image plane (photos held out, `tilt_eval.py`)",
            "",
            "Trained without the Sign-Language-Digits photos; their landmarks (with "
            "MediaPipe z) turned by the angle about a random in-plane axis; no "
            "temperature. Accepted and right / None rejected:",
            "",
            "| variant | " + " | ".join(f"{a} deg" for a in next(iter(tilt.values()))) + " |",
            "|---" * (1 + len(next(iter(tilt.values())))) + "|",
        ]
        for name, rows in tilt.items():
            cells = " | ".join(
                f"{pct(r.get('accepted_correct'))} / {pct(r.get('rejected'))}"
                for r in rows.values()
            )
            lines.append(f"| `{name}` | {cells} |")
    lines += [
        "",
        "## HaGRID photos (another camera and people, never trained on)",
        "",
        "| photo | true | " + " | ".join(shipped) + " |",
        "|---" * (2 + len(shipped)) + "|",
    ]
    rows = {v: {r["file"]: r for r in s["hagrid_rows"]} for v, s in shipped.items()}
    first = next(iter(rows.values()))
    for f, r in first.items():
        cells = " | ".join(f"{rows[v][f]['pred']} {rows[v][f]['confidence']:.2f}" for v in rows)
        lines.append(f"| {f} | {r['true']} | {cells} |")
    lines += [
        "",
        "![reliability](reliability.png)",
        "",
        "![sources](loso_sources.png)",
        "",
        "![threshold](threshold.png)",
        "",
    ]
    return "\n".join(lines)


BEGIN, END = "<!-- loso:begin -->", "<!-- loso:end -->"
DOCS = (REPORT_DIR.parent / "MODEL_CARD.md", REPORT_DIR.parent / "README.md")


def headline(variants: dict[str, Any]) -> str:
    """The LOSO table the model card and the README carry (between the markers)."""
    shown = {n: variants[n] for n in ("paper", DEFAULT) if n in variants}
    lines = [*loso_table(shown), ""]
    if DEFAULT in variants:
        s = variants[DEFAULT]["calibrated"]["summary"]
        goals = [
            ("accuracy, mean over sources", s["accuracy"]["mean"], GOALS["accuracy"]),
            ("accuracy, worst source", s["accuracy"]["worst"], GOALS["worst_accuracy"]),
            ("None rejected, mean", s["rejected"]["mean"], GOALS["rejected"]),
            ("true gestures accepted, mean", s["accepted"]["mean"], GOALS["accepted"]),
        ]
        lines += [f"Targets for `{DEFAULT}` (the shipped default):", ""]
        lines += ["| figure | reached | target | |", "|---|---|---|---|"]
        for name, v, goal in goals:
            lines.append(
                f"| {name} | {pct(v)} | >= {pct(goal)} | {'met' if v >= goal else 'NOT met'} |"
            )
    return "\n".join(lines)


def update_docs(text: str) -> None:
    for path in DOCS:
        doc = path.read_text()
        if BEGIN in doc and END in doc:
            head, rest = doc.split(BEGIN, 1)
            path.write_text(f"{head}{BEGIN}\n{text}\n{END}{rest.split(END, 1)[1]}")


def main() -> None:
    data = full_dataset(data_root())
    loso = loso_figures(data)
    shipped = shipped_scores(data)
    split: dict[str, Any] = {}
    for path in sorted(REPORT_DIR.glob("random_split_*.json")):
        split.update(json.loads(path.read_text()))
    REPORT_DIR.mkdir(parents=True, exist_ok=True)
    (REPORT_DIR / "loso.json").write_text(json.dumps(loso, indent=1) + "\n")
    (REPORT_DIR / "metrics.json").write_text(json.dumps(shipped, indent=1) + "\n")
    (REPORT_DIR / "report.md").write_text(markdown(loso, shipped, split))
    variants = loso["variants"]
    if DEFAULT in variants:
        plot_reliability(variants[DEFAULT], REPORT_DIR / "reliability.png")
        plot_threshold(variants[DEFAULT], REPORT_DIR / "threshold.png")
        plot_sources(variants, REPORT_DIR / "loso_sources.png")
    print("\n".join(loso_table(variants)))
    update_docs(headline(variants))
    if DEFAULT in variants:
        s = variants[DEFAULT]["calibrated"]["summary"]
        checks = {
            "accuracy": s["accuracy"]["mean"],
            "worst_accuracy": s["accuracy"]["worst"],
            "rejected": s["rejected"]["mean"],
            "accepted": s["accepted"]["mean"],
        }
        for k, v in checks.items():
            print(
                f"{DEFAULT} {k}: {pct(v)} (target {pct(GOALS[k])}) "
                f"{'MET' if v >= GOALS[k] else 'NOT MET'}"
            )
        chosen = choose_threshold(variants[DEFAULT]["threshold_sweep"])
        print(f"threshold chosen on LOSO: {chosen:.2f} (shipped {DEFAULT_THRESHOLD:.2f})")
        if "enrolment" in variants[DEFAULT]:
            e = variants[DEFAULT]["enrolment"]["summary"]
            print(
                f"enrolment ({e['persons']} persons): accuracy "
                f"{pct(e['base_accuracy_mean'])} -> {pct(e['enrolled_accuracy_mean'])}, "
                f"None rejected {pct(e['base_rejected_mean'])} -> "
                f"{pct(e['enrolled_rejected_mean'])}"
            )
    for v, s in shipped.items():
        h = s["hagrid"]
        print(
            f"HaGRID, shipped {v}: accuracy {pct(h.get('accuracy'))}, accepted "
            f"{pct(h.get('accepted'))}, None rejected {pct(h.get('rejected'))}"
        )
    print(f"report in {REPORT_DIR}")


if __name__ == "__main__":
    main()
