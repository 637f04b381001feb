#!/usr/bin/env python3
"""Writes the worked examples of docs/ANALYSIS.md ("Inputs"): one simulated
two-alternative roughness experiment (which of two surfaces looks rougher)
as PsychoPy Builder and jsPsych would have saved it, its aggregated x/n/k
table, and a PsychoPy yes/no experiment.

The files follow the writers of those tools: PsychoPy's
ExperimentHandler.saveAsWideText (UTF-8 with a byte-order mark, every field
followed by a comma, fields quoted only when they hold a comma or a line
break, Python's True/False/None; CRLF when run on Windows) and jsPsych 7's
data.get().json() / .csv() (an array of flat objects; CSV with every field
quoted, quotes doubled, CRLF, null written as "null", absent keys empty).
Run from this folder: python3 make_examples.py
"""
import json
import math
import random

ANGLES = [30, 60]
LEVELS = [0.0, 0.03, 0.06, 0.1, 0.15]
REPS = 10
SEED = 1
KAPPA, K, BETA = 0.08, 1.0, 2.0


def p_correct(s, theta):
    alpha = KAPPA * math.tan(math.radians(theta)) ** -K
    return 0.5 + 0.5 * (1 - math.exp(-((s / alpha) ** BETA)))


def trials(seed):
    rng = random.Random(seed)
    out = []
    conds = [(t, s) for t in ANGLES for s in LEVELS]
    for rep in range(REPS):
        order = list(range(len(conds)))
        rng.shuffle(order)
        for i, c in enumerate(order):
            theta, s = conds[c]
            side = rng.choice(["left", "right"])
            correct = rng.random() < p_correct(s, theta)
            key = side if correct else ("right" if side == "left" else "left")
            rt = 0.45 + rng.expovariate(2.0)
            out.append(dict(rep=rep, n_in_rep=i, index=c, theta=theta, s=s,
                            side=side, key=key, correct=correct, rt=rt))
    return out


def fmt(v):
    """str() as PsychoPy writes a value."""
    return str(v)


def psychopy_field(v):
    text = fmt(v)
    return '"%s"' % text if ("," in text or "\n" in text) else text


def write_psychopy_2afc(path):
    header = ["s", "theta_deg", "test_side", "corrAns", "test_image",
              "ref_image", "trials.thisRepN", "trials.thisTrialN",
              "trials.thisN", "trials.thisIndex", "trials.ran", "thisRow.t",
              "notes", "instructions.started", "instructions.stopped",
              "key_resp_instr.keys", "key_resp_instr.rt",
              "key_resp_instr.duration", "trial.started", "fixation.started",
              "test_stim.started", "ref_stim.started", "key_resp.started",
              "trial.stopped", "key_resp.keys", "key_resp.corr", "key_resp.rt",
              "key_resp.duration", "participant", "session", "date",
              "expName", "psychopyVersion", "frameRate", "expStart"]
    info = {"participant": "P01", "session": "001",
            "date": "2024-03-14_10h22.31.456", "expName": "roughness2afc",
            "psychopyVersion": "2023.2.3", "frameRate": 59.94007584188829,
            "expStart": "2024-03-14 10h22.31.412009 +0100"}
    rows = []
    t = 14.2
    # The instructions routine, outside the loop: a row of its own.
    rows.append(dict(info, **{"thisRow.t": 14.18, "instructions.started":
                              0.05, "instructions.stopped": 14.17,
                              "key_resp_instr.keys": ["return", "space"],
                              "key_resp_instr.rt": [13.1, 14.1],
                              "key_resp_instr.duration": [None, None],
                              "notes": "lights dimmed, door closed\n"
                                       "observer wears glasses"}))
    for n, tr in enumerate(trials(SEED)):
        start = t
        t += 1.5 + tr["rt"]
        test = "stimuli/2.5d_s%g_th%d.png" % (tr["s"], tr["theta"])
        row = dict(info)
        row.update({"s": tr["s"], "theta_deg": tr["theta"],
                    "test_side": tr["side"], "corrAns": tr["side"],
                    "test_image": test,
                    "ref_image": "stimuli/diffuse_th%d.png" % tr["theta"],
                    "trials.thisRepN": tr["rep"],
                    "trials.thisTrialN": tr["n_in_rep"], "trials.thisN": n,
                    "trials.thisIndex": tr["index"], "trials.ran": 1,
                    "thisRow.t": round(t, 6), "trial.started": round(start, 6),
                    "fixation.started": round(start + 0.0167, 6),
                    "test_stim.started": round(start + 0.5171, 6),
                    "ref_stim.started": round(start + 0.5171, 6),
                    "key_resp.started": round(start + 0.5171, 6),
                    "trial.stopped": round(t, 6), "key_resp.keys": tr["key"],
                    "key_resp.corr": 1 if tr["correct"] else 0,
                    "key_resp.rt": round(tr["rt"], 6),
                    "key_resp.duration": None})
        rows.append(row)
    with open(path, "w", encoding="utf-8-sig", newline="") as f:
        f.write("".join(h + "," for h in header) + "\r\n")
        for row in rows:
            f.write("".join((psychopy_field(row[h]) if h in row else "") + ","
                            for h in header) + "\r\n")


def jspsych_records(subject):
    recs = []
    elapsed = 0
    index = 0

    def add(data, dt):
        nonlocal elapsed, index
        elapsed += dt
        d = dict(data)
        d.update(trial_index=index, time_elapsed=elapsed, subject=subject)
        index += 1
        recs.append(d)

    add({"success": True, "timeout": False, "failed_images": [],
         "failed_audio": [], "failed_video": [], "trial_type": "preload",
         "internal_node_id": "0.0-0.0"}, 412)
    add({"rt": 9231, "stimulus": "<p>Which surface looks rougher, the left "
         "or the right one?</p><p>Press \u2190 or \u2192.</p>",
         "response": " ", "trial_type": "html-keyboard-response",
         "internal_node_id": "0.0-1.0"}, 9240)
    for n, tr in enumerate(trials(SEED)):
        node = "0.0-2.0-%d.%d" % (0, n)
        add({"rt": None, "stimulus": '<div style="font-size:60px;">+</div>',
             "response": None, "task": "fixation",
             "trial_type": "html-keyboard-response",
             "internal_node_id": node.replace("-%d.%d" % (0, n),
                                              "-0.%d" % (2 * n))}, 500)
        test = '<img src="stimuli/2.5d_s%g_th%d.png">' % (tr["s"], tr["theta"])
        ref = '<img src="stimuli/diffuse_th%d.png">' % tr["theta"]
        pair = test + ref if tr["side"] == "left" else ref + test
        add({"rt": round(tr["rt"] * 1000, 1),
             "stimulus": '<div class="pair">' + pair + "</div>",
             "response": "arrow" + tr["key"], "task": "response",
             "s": tr["s"], "theta_deg": tr["theta"],
             "test_side": tr["side"],
             "correct_response": "arrow" + tr["side"],
             "correct": tr["correct"],
             "trial_type": "html-keyboard-response",
             "internal_node_id": "0.0-2.0-0.%d" % (2 * n + 1)},
            int(1000 * tr["rt"]) + 16)
    return recs


def write_jspsych_csv(path, recs):
    columns = []
    for r in recs:
        for k in r:
            if k not in columns:
                columns.append(k)

    def js(v):
        if v is None:
            return "null"
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (list, dict)):
            return json.dumps(v, separators=(",", ":"))
        if isinstance(v, float) and v == int(v):
            return str(int(v))
        return str(v)

    lines = [",".join('"%s"' % c.replace('"', '""') for c in columns)]
    for r in recs:
        lines.append(",".join(
            '"%s"' % (js(r[c]) if c in r else "").replace('"', '""')
            for c in columns))
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write("\r\n".join(lines) + "\r\n")


def write_aggregated(path):
    counts = {}
    for tr in trials(SEED):
        key = (tr["theta"], tr["s"])
        n, k = counts.get(key, (0, 0))
        counts[key] = (n + 1, k + (1 if tr["correct"] else 0))
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write("x\tn\tk\ttheta_deg\tobserver\n")
        for (theta, s) in sorted(counts):
            n, k = counts[(theta, s)]
            f.write("%g\t%d\t%d\t%d\tP01\n" % (s, n, k, theta))


def write_psychopy_yesno(path):
    # Single interval: "does this surface look rough?" y / n, 3 s to answer.
    header = ["s", "trials.thisRepN", "trials.thisTrialN", "trials.thisN",
              "trials.thisIndex", "thisRow.t", "notes", "key_resp.keys",
              "key_resp.rt", "participant", "session", "date", "expName",
              "psychopyVersion", "frameRate"]
    info = {"participant": "P02", "session": "001",
            "date": "2024-03-15_09h02.11.020", "expName": "roughness_yesno",
            "psychopyVersion": "2023.2.3", "frameRate": 60.00240009600384}
    rng = random.Random(5)
    levels = [0.0, 0.03, 0.06, 0.09, 0.12]
    rows = []
    n = 0
    for rep in range(6):
        order = list(range(len(levels)))
        rng.shuffle(order)
        for i, c in enumerate(order):
            s = levels[c]
            p = 0.05 + 0.9 / (1 + math.exp(-(s - 0.06) / 0.012))
            u = rng.random()
            key = None if n == 17 else ("y" if rng.random() < p else "n")
            row = dict(info, **{"s": s, "trials.thisRepN": rep,
                                "trials.thisTrialN": i, "trials.thisN": n,
                                "trials.thisIndex": c,
                                "thisRow.t": round(2.0 + 2.7 * n, 4),
                                "key_resp.keys": key,
                                "key_resp.rt": None if key is None else
                                round(0.4 + rng.random(), 4)})
            rows.append(row)
            n += 1
    with open(path, "w", encoding="utf-8-sig", newline="") as f:
        f.write("".join(h + "," for h in header) + "\n")
        for row in rows:
            f.write("".join((psychopy_field(row[h]) if h in row else "") + ","
                            for h in header) + "\n")


if __name__ == "__main__":
    write_psychopy_2afc("P01_roughness2afc_2024-03-14_10h22.31.456.csv")
    recs = jspsych_records("P01")
    with open("jspsych_roughness2afc_P01.json", "w", encoding="utf-8") as f:
        f.write(json.dumps(recs, indent="\t", ensure_ascii=False) + "\n")
    write_jspsych_csv("jspsych_roughness2afc_P01.csv", recs)
    write_aggregated("roughness2afc_P01_counts.tsv")
    write_psychopy_yesno("P02_roughness_yesno_2024-03-15_09h02.11.020.csv")
