"""The evaluation as Markdown: paper Table 2's layout (rows: models, ablations, baselines,
then the test data; columns: reconstruction, then generation), and a per-action table."""

from __future__ import annotations

import math
from typing import Any

# (key in a result's "overall", header, scale, digits); the header says the unit
COLUMNS: tuple[tuple[str, str, float, int], ...] = (
    ("translation_l1x100", "transl. ↓", 1.0, 2),
    ("orientation_l1x100", "orient. ↓", 1.0, 2),
    ("pose_l1x100", "pose ↓", 1.0, 2),
    ("mpjpe_mm", "MPJPE mm ↓", 1.0, 1),
    ("mpvpe_mm", "MPVPE mm ↓", 1.0, 1),
    ("goal_distance_m", "goal dist. m ↓", 1.0, 3),
    ("apd_m", "APD m ↑", 1.0, 3),
    ("action_recognised", "action acc. % ↑", 100.0, 1),
    ("fid", "FID ↓", 1.0, 2),
    ("success", "success % ↑", 100.0, 1),
    ("nontarget_penetration_rate", "non-target pen. % ↓", 100.0, 1),
    ("grounding_correct", "grounding % ↑", 100.0, 1),
    ("target_contact", "contact % ↑", 100.0, 1),
    ("foot_skating_ratio", "skating % ↓", 100.0, 1),
    ("outside_room_rate", "outside room % ↓", 100.0, 1),
)
FAMILY_COLUMNS: tuple[tuple[str, str, float, int], ...] = (
    ("grounding_correct", "grounding %", 100.0, 1),
    ("goal_distance_m", "goal dist. m", 1.0, 3),
    ("success", "success %", 100.0, 1),
)
PER_CASE_MAX = 50  # reports with at most this many cases list every sentence
CASE_COLUMNS: tuple[tuple[str, str, float, int], ...] = (
    ("grounding_correct", "grounded", 1.0, 0),
    ("success", "success %", 100.0, 0),
    ("goal_distance_m", "goal dist. m", 1.0, 3),
    ("nontarget_penetration_rate", "non-target pen. %", 100.0, 1),
)
ACTION_COLUMNS: tuple[tuple[str, str, float, int], ...] = (
    ("goal_distance_m", "goal dist. m", 1.0, 3),
    ("goal_distance_nearest_vertex_m", "goal dist. (nearest vertex) m", 1.0, 3),
    ("apd_m", "APD m", 1.0, 3),
    ("action_recognised", "action acc. %", 100.0, 1),
    ("success", "success %", 100.0, 1),
    ("target_contact", "contact %", 100.0, 1),
    ("nontarget_penetration_rate", "non-target pen. %", 100.0, 1),
    ("collision_distance_m", "collision dist. m", 1.0, 4),
    ("foot_skating_m", "foot skating m", 1.0, 3),
    ("foot_skating_ratio", "skating %", 100.0, 1),
    ("outside_room_rate", "outside room %", 100.0, 1),
)


def _cell(values: dict[str, Any], key: str, scale: float, digits: int) -> str:
    value = values.get(key)
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value * scale:.{digits}f}"


def _row(name: str, values: dict[str, Any], columns) -> str:
    return "| " + " | ".join([name] + [_cell(values, *c[:1], *c[2:]) for c in columns]) + " |"


def _header(first: str, columns) -> list[str]:
    return ["| " + " | ".join([first] + [c[1] for c in columns]) + " |",
            "|" + "---|" * (len(columns) + 1)]


def _label(result: dict[str, Any]) -> str:
    baseline = result.get("baseline", "none")
    return result["name"] + ("" if baseline in (None, "none") else f" ({baseline})")


def markdown(report: dict[str, Any]) -> str:
    """The Table 2 layout for every model and the data, then per-action figures."""
    lines = [f"# Evaluation: {report['cases_source']}", "",
             f"{report['cases']} cases; {report['options']['samples']} samples each "
             f"(APD over {report['options']['apd_samples']}); baseline "
             f"{report['options']['baseline']}. Reconstruction: L1 x 100 of pelvis "
             "translation (m), global orientation (6D), body pose (axis-angle); MPJPE over "
             "22 joints, MPVPE over the proxy mesh. Skating: share of frames with a foot "
             "below 5 cm moving faster than 0.5 m/s (30 fps). Refinement "
             f"{'on' if report['options'].get('refine') else 'off'}. "
             "Definitions: docs/metrics.md.", ""]
    lines += _header("model", COLUMNS)
    for result in report["models"]:
        lines.append(_row(_label(result), {**result["overall"], "fid": result.get("fid")},
                          COLUMNS))
    if report.get("data"):
        lines.append(_row("test data", report["data"]["overall"], COLUMNS))
    families = sorted({f for r in report["models"] for f in r.get("per_relation_family", {})})
    if families:
        lines += ["", "## per relation family", ""]
        lines += _header("model / family", FAMILY_COLUMNS)
        for result in report["models"]:
            for family in families:
                lines.append(_row(f"{_label(result)}: {family}",
                                  result["per_relation_family"].get(family, {}),
                                  FAMILY_COLUMNS))
    if 0 < report.get("cases", 0) <= PER_CASE_MAX:
        lines += ["", "## per sentence", ""]
        lines += _header("model: sentence", CASE_COLUMNS)
        for result in report["models"]:
            for case_id, figures in result.get("per_case", {}).items():
                text = case_id.split(":", 2)[-1]
                lines.append(_row(f"{_label(result)}: {text}", figures, CASE_COLUMNS))
    for action in report.get("actions", []):
        lines += ["", f"## {action.replace('_', ' ')}", ""]
        lines += _header("model", ACTION_COLUMNS)
        for result in report["models"]:
            lines.append(_row(_label(result), result["per_action"].get(action, {}),
                              ACTION_COLUMNS))
        if report.get("data"):
            lines.append(_row("test data", report["data"]["per_action"].get(action, {}),
                              ACTION_COLUMNS))
    return "\n".join(lines) + "\n"
