"""Referring sentences for synthesised samples, Sr3D style: ``<action> <target> [<relation>]``.

``describe(scene, target_id, action, rng)`` writes one sentence such as "sit on the armchair
closest to the desk", "walk to the table that is between the sofa and the tv stand" or, for
the only bed of a room, "lie down on the bed". The relation is one that singles the target out
among the objects of its label (``humanise.synth.relations``); the templates below turn it into
words. ``read_sr3d`` and ``swap_verb`` bring Sr3D's own sentences for ScanNet scans into the
same form ("find the chair that is closest to the door" -> "sit on the chair that is closest
to the door"), as HUMANISE does. ``docs/language.md`` lists every template.
"""

from __future__ import annotations

import ast
import csv
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from humanise.errors import UserError
from humanise.scene.types import Scene
from humanise.synth.actions import REGISTRY
from humanise.synth.relations import (
    FAMILIES,
    NEAR_MAX,
    SceneRelations,
    nameable,
    relation_candidates,
)

SHORT_FORM_PROBABILITY = 0.5  # a target whose label is unique: the short form this often
FAMILY_ORDER = ("horizontal", "vertical", "between", "allocentric", "support")


@dataclass(frozen=True)
class Template:
    """A sentence pattern.

    Attributes:
        pattern: the sentence with placeholders: ``{act}`` the action phrase, ``{t}`` the
            target label, ``{be}`` / ``{has}`` is/are, has/have (agreeing with the target),
            ``{it_t}`` it/them for the target, ``{a}`` / ``{b}`` the anchors with their article
            ("the door", or "a nightstand" when nightstands repeat), ``{an_a}`` the first
            anchor with an indefinite article, ``{a_poss}`` its possessive ("the sofa's"),
            ``{it_a}`` it/them for it, ``{side}`` / ``{mirror}`` left/right and the other one.
        when: "always"; "contrast" (a superlative: the target's label must repeat); "near"
            (the target within ``NEAR_MAX`` of the anchor).
    """

    pattern: str
    when: str = "always"


def _t(*patterns: str, when: str = "always") -> tuple[Template, ...]:
    return tuple(Template(p, when) for p in patterns)


# Allocentric sides are the anchor's own (``relations.anchor_axes``). "To the left of the sofa"
# reads in the sofa's own frame; the Sr3D-style "looking at the front of the sofa" clause puts
# the listener opposite the sofa, so that the same place is on the listener's *right*: those
# templates say ``{mirror}``.
TEMPLATES: dict[str, tuple[Template, ...]] = {
    "short": _t("{act} the {t}"),
    "closest": _t(
        "{act} the {t} closest to {a}", "{act} the {t} that {be} closest to {a}",
        "{act} the {t} nearest to {a}", "{act} the {t} that {be} nearest to {a}",
        when="contrast",
    ) + _t(
        "{act} the {t} next to {a}", "{act} the {t} that {be} next to {a}",
        "{act} the {t} beside {a}", "{act} the {t} near {a}", "{act} the {t} that {be} near {a}",
        when="near",
    ),
    "farthest": _t(
        "{act} the {t} farthest from {a}", "{act} the {t} that {be} farthest from {a}",
        "{act} the {t} furthest from {a}", "{act} the {t} that {be} farthest away from {a}",
    ),
    "above": _t("{act} the {t} above {a}", "{act} the {t} that {be} above {a}",
                "{act} the {t} over {a}"),
    "below": _t("{act} the {t} below {a}", "{act} the {t} that {be} below {a}",
                "{act} the {t} under {a}", "{act} the {t} beneath {a}",
                "{act} the {t} underneath {a}"),
    "between": _t("{act} the {t} between {a} and {b}",
                  "{act} the {t} that {be} between {a} and {b}",
                  "{act} the {t} in between {a} and {b}"),
    "side": _t(
        "{act} the {t} to the {side} of {a}", "{act} the {t} that {be} to the {side} of {a}",
        "{act} the {t} on the {side} side of {a}", "{act} the {t} on {a_poss} {side}",
        "looking at the front of {a}, {act} the {t} on the {mirror} of {it_a}",
        "facing the front of {a}, {act} the {t} that {be} to the {mirror} of {it_a}",
    ),
    "front": _t("{act} the {t} in front of {a}", "{act} the {t} that {be} in front of {a}",
                "{act} the {t} that {be} located in front of {a}"),
    "behind": _t("{act} the {t} behind {a}", "{act} the {t} that {be} behind {a}",
                 "{act} the {t} that {be} located behind {a}"),
    "on": _t("{act} the {t} on {a}", "{act} the {t} that {be} on {a}",
             "{act} the {t} on top of {a}", "{act} the {t} that {be} on top of {a}",
             "{act} the {t} resting on {a}"),
    "supporting": _t("{act} the {t} with {an_a} on top", "{act} the {t} with {an_a} on {it_t}",
                     "{act} the {t} with {an_a} on top of {it_t}",
                     "{act} the {t} that {has} {an_a} on top",
                     "{act} the {t} that {has} {an_a} on {it_t}"),
}
_TEMPLATE_SET = {"left": "side", "right": "side"}

# labels ending in "s" that are singular
_SINGULAR_S = frozenset({"glass", "bus", "chess", "canvas", "atlas", "gas", "lens", "series",
                         "species", "iris", "cactus", "bonus", "fungus", "boss"})


def is_plural(label: str) -> bool:
    """Whether a (lower-case) label names a plural ("curtains", "kitchen cabinets")."""
    last = label.split()[-1] if label.split() else label
    return last.endswith("s") and not last.endswith(("ss", "us", "is")) and \
        last not in _SINGULAR_S


def indefinite(label: str) -> str:
    """The label with "a"/"an" (plurals stay bare: "books")."""
    if is_plural(label):
        return label
    vowel = label[:1] in "aeiou" and not label.startswith(("uni", "use", "eu", "one"))
    return f"{'an' if vowel else 'a'} {label}"


@dataclass(frozen=True)
class Reference:
    """A referring sentence for one target.

    Attributes:
        text: the full sentence, lower case, no trailing period.
        action: walk | sit | stand_up | lie_down.
        target_id: the target's object id.
        target_label: its label.
        relation: one of ``relations.RELATIONS``, or None (the short form of a unique label).
        anchor_ids: the anchors' object ids, in the order the sentence names them.
        template: the pattern used, with the action phrase filled in ("sit on the {t} closest
            to {a}"), for the QA report and reproducibility.
    """

    text: str
    action: str
    target_id: int
    target_label: str
    relation: str | None
    anchor_ids: tuple[int, ...]
    template: str


def _check_action(action: str) -> None:
    if action not in REGISTRY:
        raise UserError(f"unknown action {action!r}; choose one of {', '.join(REGISTRY)}")


def _fill(template: Template, phrase: str, target_label: str, anchor_nps: list[str],
          anchor_labels: list[str], relation: str | None) -> str:
    plural_t = is_plural(target_label)
    first = anchor_labels[0] if anchor_labels else ""
    values = {
        "act": phrase, "t": target_label, "be": "are" if plural_t else "is",
        "has": "have" if plural_t else "has", "it_t": "them" if plural_t else "it",
        "a": (anchor_nps + ["", ""])[0], "b": (anchor_nps + ["", ""])[1],
        "an_a": indefinite(first) if first else "",
        "a_poss": (f"the {first}'" if is_plural(first) else f"the {first}'s") if first else "",
        "it_a": "them" if first and is_plural(first) else "it",
        "side": relation or "",
        "mirror": {"left": "right", "right": "left"}.get(relation or "", ""),
    }
    return template.pattern.format(**values)


def describe(scene: Scene | SceneRelations, target_id: int, action: str,
             rng: np.random.Generator) -> Reference | None:
    """A sentence that singles out the target, or None when no relation does (and its label
    is not unique in the scene).

    A target whose label is unique gets the short form ("lie down on the bed") with
    probability ``SHORT_FORM_PROBABILITY``, and always when it has no relation. Otherwise a
    relation family is drawn uniformly among those that single the target out, then one of its
    relations, a template and an action phrase, all from ``rng``. Unnameable targets (walls,
    floors, unlabelled things) get None. Whether the action suits the target (sitting on a
    lamp) is the caller's business. Pass a ``SceneRelations`` instead of the scene to share
    its distance computations across targets.

    Raises:
        UserError: an unknown action.
        KeyError: no object ``target_id`` in the scene.
    """
    _check_action(action)
    rel = scene if isinstance(scene, SceneRelations) else SceneRelations.of(scene)
    target = rel.get(target_id)
    if not nameable(target):
        return None
    candidates = relation_candidates(rel, target_id)
    if not candidates and not rel.unique(target):
        return None
    if rel.unique(target) and (not candidates or rng.random() < SHORT_FORM_PROBABILITY):
        return realise(rel, target_id, action, None, (), rng)
    families = [f for f in FAMILY_ORDER if any(FAMILIES[r] == f for r, _ in candidates)]
    family = families[int(rng.integers(len(families)))]
    in_family = [c for c in candidates if FAMILIES[c[0]] == family]
    relation, anchor_ids = in_family[int(rng.integers(len(in_family)))]
    if relation == "between" and rng.random() < 0.5:
        anchor_ids = anchor_ids[::-1]
    return realise(rel, target_id, action, relation, anchor_ids, rng)


def realise(scene: Scene | SceneRelations, target_id: int, action: str, relation: str | None,
            anchor_ids: tuple[int, ...], rng: np.random.Generator) -> Reference:
    """The sentence for a given relation (None: the short form), with a template and an action
    phrase drawn from ``rng``; anchors are named in the order given. It does not check that the
    relation holds or singles the target out: ``describe`` draws from ``relation_candidates``.

    Raises:
        UserError: an unknown action.
        ValueError: an unknown relation, or the wrong number of anchors for it.
    """
    _check_action(action)
    if relation is not None and relation not in FAMILIES:
        raise ValueError(f"unknown relation {relation!r}")
    if len(anchor_ids) != (0 if relation is None else 2 if relation == "between" else 1):
        raise ValueError(f"{relation} with {len(anchor_ids)} anchors")
    rel = scene if isinstance(scene, SceneRelations) else SceneRelations.of(scene)
    target = rel.get(target_id)
    anchors = [rel.get(i) for i in anchor_ids]
    phrases = REGISTRY[action].verbs
    if relation is None:
        eligible = list(TEMPLATES["short"])
    else:
        near = rel.distance(target, anchors[0]) <= NEAR_MAX
        contrast = bool(rel.distractors(target))
        family = TEMPLATES[_TEMPLATE_SET.get(relation, relation)]
        eligible = [t for t in family if t.when == "always" or (t.when == "near" and near)
                    or (t.when == "contrast" and contrast)] or list(family)
    template = eligible[int(rng.integers(len(eligible)))]
    phrase = phrases[int(rng.integers(len(phrases)))]
    nps = [f"the {a.label}" if rel.unique(a) else indefinite(a.label) for a in anchors]
    text = _fill(template, phrase, target.label, nps, [a.label for a in anchors], relation)
    return Reference(text.lower(), action, target.id, target.label, relation, tuple(anchor_ids),
                     template.pattern.replace("{act}", phrase))


# --- Sr3D ---------------------------------------------------------------------------------

# Sr3D's fine reference types -> ours
SR3D_RELATIONS = {"closest": "closest", "farthest": "farthest", "above": "above",
                  "below": "below", "between": "between", "left": "left", "right": "right",
                  "front": "front", "back": "behind", "supported-by": "on",
                  "supporting": "supporting"}
SR3D_REQUIRED = ("scan_id", "target_id", "utterance")
_LEADING_VERB = re.compile(
    r"^(?:find|choose|select|pick(?: out)?|locate|identify|point to|point at|look for)\b\s*")
_DETERMINER = re.compile(r"^(?:the|a|an|this|that|these|those)\b")
_VIEWPOINT = re.compile(r"^((?:looking|facing|standing|when looking|if you (?:look|face))\b"
                        r"[^,]*,)\s*")


@dataclass(frozen=True)
class Sr3DRecord:
    """One row of an Sr3D csv (ReferIt3D's synthetic references for ScanNet).

    Attributes:
        scan_id: the ScanNet scan ("scene0525_00").
        target_id: ScanNet's ``objectId`` of the target (0-based; see ``scene_target_id``).
        utterance: the sentence as written ("find the chair that is closest to the door").
        stimulus_id: ``<scan>-<instance_type>-<n>-<target>-<distractors...>``, or "".
        instance_type: the target's category ("office chair"), or "" when neither this
            column nor the stimulus id gives it.
        reference_type: Sr3D's fine type ("closest", "supported-by", "back", ...), or "".
        coarse_reference_type: "horizontal", "vertical", "support", "between",
            "allocentric", or "".
        anchor_ids: the anchors' ``objectId``.
        anchors_types: the anchors' categories.
        distractor_ids: the same-category objects' ``objectId``.
        line: the row's line in the file (for messages).
    """

    scan_id: str
    target_id: int
    utterance: str
    stimulus_id: str = ""
    instance_type: str = ""
    reference_type: str = ""
    coarse_reference_type: str = ""
    anchor_ids: tuple[int, ...] = ()
    anchors_types: tuple[str, ...] = ()
    distractor_ids: tuple[int, ...] = ()
    line: int = 0

    @property
    def scene_target_id(self) -> int:
        """The target's id in a Scene loaded by ``humanise.scene.scannet`` (objectId + 1)."""
        return self.target_id + 1

    @property
    def scene_anchor_ids(self) -> tuple[int, ...]:
        return tuple(i + 1 for i in self.anchor_ids)

    @property
    def relation(self) -> str | None:
        """The reference type in this module's names, or None when unknown."""
        return SR3D_RELATIONS.get(self.reference_type)


def _parse_list(value: str | None, kind: type, column: str, line: int,
                path: Path) -> tuple:
    if value is None or not value.strip():
        return ()
    try:
        parsed = ast.literal_eval(value.strip())  # a literal only: nothing is executed
    except (ValueError, SyntaxError, MemoryError, RecursionError):
        parsed = None
    if isinstance(parsed, kind):
        parsed = [parsed]
    if not isinstance(parsed, (list, tuple)) or not all(
            isinstance(v, kind) and not isinstance(v, bool) for v in parsed):
        raise UserError(f"line {line}: malformed {column} {_short(value)} (expected a list of "
                        f"{'integers' if kind is int else 'strings'})", path)
    return tuple(parsed)


def _short(value: str) -> str:
    text = " ".join(str(value).split())
    return repr(text if len(text) <= 60 else text[:57] + "...")


def read_sr3d(path: str | Path) -> list[Sr3DRecord]:
    """Read an Sr3D csv (``sr3d.csv``, ``sr3d_train.csv``...).

    Columns ``scan_id``, ``target_id`` and ``utterance`` are required; ``stimulus_id``,
    ``instance_type``, ``reference_type``, ``coarse_reference_type``, ``anchor_ids``,
    ``anchors_types`` and ``distractor_ids`` are read when present (list columns as Python or
    JSON list literals, "[3, 12]", "['door']"); other columns are ignored.

    Raises:
        UserError: a missing or unreadable file, missing columns, or a row whose target id is
            not an integer, whose utterance or scan id is empty, or whose lists are malformed
            (one line naming the file, the row's line and the problem).
    """
    path = Path(path)
    if not path.is_file():
        raise UserError("Sr3D file not found", path)
    records = []
    try:
        with path.open(newline="", encoding="utf-8-sig") as handle:
            reader = csv.DictReader(handle)
            if reader.fieldnames is None:
                raise UserError("empty Sr3D file (no header row)", path)
            columns = {name.strip() for name in reader.fieldnames if name}
            missing = [c for c in SR3D_REQUIRED if c not in columns]
            if missing:
                raise UserError(f"not an Sr3D csv: missing column(s) {', '.join(missing)}", path)
            for row in reader:
                line = reader.line_num
                row = {(k or "").strip(): v for k, v in row.items()}
                records.append(_record(row, line, path))
    except csv.Error as error:
        raise UserError(f"malformed csv ({error})", path) from None
    except UnicodeDecodeError:
        raise UserError("not a UTF-8 text file", path) from None
    return records


def _record(row: dict[str, str | None], line: int, path: Path) -> Sr3DRecord:
    def text(column: str) -> str:
        value = row.get(column)
        return " ".join(value.split()) if isinstance(value, str) else ""

    scan_id, utterance, raw_target = text("scan_id"), text("utterance"), text("target_id")
    if not scan_id:
        raise UserError(f"line {line}: empty scan_id", path)
    if not utterance:
        raise UserError(f"line {line}: empty utterance", path)
    try:
        target_id = int(raw_target)
    except ValueError:
        raise UserError(f"line {line}: target_id {_short(raw_target)} is not an integer",
                        path) from None
    if target_id < 0:
        raise UserError(f"line {line}: negative target_id {target_id}", path)
    stimulus = text("stimulus_id")
    instance_type = text("instance_type")
    if not instance_type and stimulus.count("-") >= 2:
        instance_type = stimulus.split("-")[1].replace("_", " ")
    return Sr3DRecord(
        scan_id=scan_id, target_id=target_id, utterance=utterance, stimulus_id=stimulus,
        instance_type=instance_type.lower(), reference_type=text("reference_type"),
        coarse_reference_type=text("coarse_reference_type"),
        anchor_ids=_parse_list(row.get("anchor_ids"), int, "anchor_ids", line, path),
        anchors_types=_parse_list(row.get("anchors_types"), str, "anchors_types", line, path),
        distractor_ids=_parse_list(row.get("distractor_ids"), int, "distractor_ids", line,
                                   path),
        line=line,
    )


def swap_verb(utterance: str, action: str, rng: np.random.Generator | None = None) -> str:
    """Turn an Sr3D utterance into an instruction for ``action``.

    A leading "find / choose / select / pick / locate / identify" is replaced by the action
    phrase; a bare noun phrase ("the chair closest to the door") gets the phrase in front;
    a viewpoint clause ("looking at the front of the sofa, choose ...") stays in front.
    The phrase is the action's canonical one ("sit on"), or drawn from ``rng``. The result is
    lower case with single spaces and no trailing punctuation.

    Raises:
        UserError: an unknown action.
        ValueError: an empty utterance.
    """
    _check_action(action)
    text = " ".join(utterance.lower().split()).rstrip(" .!?;")
    if not text:
        raise ValueError("empty utterance")
    phrases = REGISTRY[action].verbs
    phrase = phrases[0] if rng is None else phrases[int(rng.integers(len(phrases)))]
    prefix = ""
    viewpoint = _VIEWPOINT.match(text)
    if viewpoint:
        prefix, text = viewpoint.group(1) + " ", text[viewpoint.end():]
    text = _LEADING_VERB.sub("", text, count=1)
    if not _DETERMINER.match(text):
        text = f"the {text}"
    return f"{prefix}{phrase} {text}"


def sr3d_reference(record: Sr3DRecord, action: str,
                   rng: np.random.Generator | None = None) -> Reference:
    """A ``Reference`` for an Sr3D row (ids in ``humanise.scene.scannet``'s numbering)."""
    return Reference(text=swap_verb(record.utterance, action, rng), action=action,
                     target_id=record.scene_target_id, target_label=record.instance_type,
                     relation=record.relation, anchor_ids=record.scene_anchor_ids,
                     template=f"sr3d:{record.reference_type or 'unknown'}")


__all__ = [
    "SHORT_FORM_PROBABILITY", "SR3D_RELATIONS", "TEMPLATES",
    "Reference", "SceneRelations", "Sr3DRecord", "Template", "describe", "indefinite",
    "is_plural", "read_sr3d", "realise", "relation_candidates", "sr3d_reference", "swap_verb",
]


def paraphrase(text: str, action: str, scene_labels: list[str] | tuple[str, ...],
               rng: np.random.Generator) -> str:
    """``text`` said another way: its leading action phrase replaced by one of the action's
    phrases (``ActionSpec.all_phrases``) and each object label it names by one of that
    label's names in the scene (``humanise.scene.synonyms.names_in_scene``), all drawn
    from ``rng``. Text that does not start with a phrase of the action keeps its verb."""
    from humanise.scene.synonyms import names_in_scene

    _check_action(action)
    text = " ".join(text.lower().split())
    phrases = REGISTRY[action].all_phrases
    lead = max((p for p in phrases if text == p or text.startswith(p + " ")), key=len,
               default=None)
    head = 0  # the phrase is never renamed ("go to bed on" names no bed)
    if lead is not None:
        chosen = phrases[int(rng.integers(len(phrases)))]
        text, head = chosen + text[len(lead):], len(chosen)
    names = names_in_scene(scene_labels)
    if not names:
        return text
    pattern = re.compile(r"\b(" + "|".join(re.escape(n) for n in
                                            sorted(names, key=len, reverse=True)) + r")\b")

    def rename(match: re.Match[str]) -> str:
        options = names[match.group(1)]
        return options[int(rng.integers(len(options)))]

    return text[:head] + pattern.sub(rename, text[head:])
