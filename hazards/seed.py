"""The example register for this robot: the hazards the paper names or implies (§4.6–4.7, §6.2–6.3).

EXAMPLE, TO BE REVIEWED — NOT AN ASSESSMENT. The scores are a plausible reading of the paper
with the robotic-care-device sheet, chosen so that every residual ends between 5 and 9 as in
§6.3; a safety reviewer must check every item before relying on any of it. Controls name the
supervisor safety function they rely on (supervisor.md) or are design / information measures.
"""

from __future__ import annotations

import math
from typing import Any

from hazards.hazard import Control, ControlStep, Estimate, HazardCategory, HazardDraft
from hazards.machine import MachineLimits
from hazards.method import RiskMethod

EXAMPLE_NOTE = "EXAMPLE register seeded on first run: to be reviewed, not an assessment"

DESIGN, GUARD, INFO = ControlStep.DESIGN, ControlStep.SAFEGUARD, ControlStep.INFORMATION


def _c(step: ControlStep, text: str, sf: str | None = None, evidence: str = "") -> Control:
    """A control; safeguards relying on a safety function cite its verification run."""
    if sf and not evidence:
        evidence = f"verification run of {sf} against the simulated plant (safety case)"
    return Control(step=step, description=text, safety_function=sf, verification=evidence)


# id, title, category, situation, harm, persons, phase, initial S F Ps A, controls,
# residual S F Ps A, rationale
_ITEMS: list[dict[str, Any]] = [
    {
        "id": "HZ-001",
        "title": "Left/right main actuator desynchronisation tilts the seat",
        "category": HazardCategory.ROBOT_MOTION,
        "situation": "One main actuator lags (lost steps, stalled side) while the user rises; "
        "the seat tilts and the frame is strained (§4.7)",
        "harm": "User slides or falls sideways from the seat; frame deformation",
        "persons": ("user",),
        "initial": (3, 3, 3, 3),
        "controls": [
            _c(
                DESIGN,
                "L-shaped rod-end ball bearings between seat and actuators relieve stress "
                "from small misalignment (range about ±20°, §4.3)",
                evidence="design review §4.3",
            ),
            _c(
                GUARD,
                "Left/right position difference monitored; all axes stop in the same tick, "
                "locked limit needs inspection",
                "SF-SYNC",
            ),
        ],
        "residual": (2, 2, 1, 1),
        "rationale": "Detection stops the seat within the tolerance; a residual tilt below the "
        "locked limit remains possible. Further reduction (mechanical coupling of both sides) "
        "is not practicable in this design; caregiver instruction covers the remainder.",
    },
    {
        "id": "HZ-002",
        "title": "Power loss: the seat descends under its own weight",
        "category": HazardCategory.ENERGY_STORAGE,
        "situation": "Mains or driver supply lost while the user is raised; the steppers have "
        "no brake (§4.6)",
        "harm": "Uncontrolled lowering, user loses balance",
        "persons": ("user", "caregiver"),
        "initial": (2, 2, 2, 3),
        "controls": [
            _c(
                DESIGN,
                "Ball-screw drive lowers slowly under the seat's own weight (§4.6)",
                evidence="design review §4.6",
            ),
            _c(
                GUARD,
                "Power-loss descent watched and logged; on return of power positions re-read, "
                "acknowledgement required, only a slow return to seat",
                "SF-POWERLOSS",
            ),
            _c(INFO, "Instructions: a caregiver stays within reach during use"),
        ],
        "residual": (2, 1, 2, 1),
        "rationale": "A slow descent under power loss is the intended safe behaviour; a brake "
        "would trap a standing user. Residual accepted with the caregiver instruction.",
    },
    {
        "id": "HZ-003",
        "title": "Singular posture of the four-bar linkage",
        "category": HazardCategory.ROBOT_MOTION,
        "situation": "Links align in a straight line; the knee's bending direction is not "
        "determined by the actuator length and angle (§4.7)",
        "harm": "Knee forced in the wrong direction",
        "persons": ("user",),
        "initial": (3, 2, 2, 3),
        "controls": [
            _c(
                DESIGN,
                "Mechanical stoppers limit the link mechanism (§4.6)",
                evidence="design review §4.6",
            ),
            _c(
                GUARD,
                "Singularity margin checked on the schedule before motion and on feedback "
                "during motion",
                "SF-SINGULAR",
            ),
        ],
        "residual": (3, 1, 1, 1),
        "rationale": "The schedule never reaches the singular posture and motion stops before "
        "the margin is crossed; severity cannot be reduced without a new linkage.",
    },
    {
        "id": "HZ-004",
        "title": "Sub-actuator overload at full extension: the seat drops forward",
        "category": HazardCategory.MECHANICAL,
        "situation": "In the final standing posture under 20 kg the sub-actuator stayed at "
        "100 % load, the driver tripped and the seat dropped forward (supplement §2)",
        "harm": "User pitched forward, fall",
        "persons": ("user",),
        "initial": (3, 3, 3, 3),
        "controls": [
            _c(
                DESIGN,
                "Sub-actuator thrust chosen at about 70 % of rated output for the manual "
                "pull-forward force (§4.2)",
                evidence="design review §4.2",
            ),
            _c(
                GUARD,
                "Load factor watched; a timer at 100 % starts a controlled return before the "
                "driver's own overload alarm",
                "SF-OVERLOAD",
            ),
            _c(INFO, "Maximum user weight about 80 kg stated in the instructions"),
        ],
        "residual": (2, 1, 2, 1),
        "rationale": "The supervisor acts before the driver trips; a stronger sub-actuator is "
        "the further measure, not practicable in this prototype.",
    },
    {
        "id": "HZ-005",
        "title": "Pinch and crush points in the links and between seat and frame",
        "category": HazardCategory.CONTACT,
        "situation": "Hands or fingers of the user or caregiver between moving links, the "
        "rotating arm or the seat and frame",
        "harm": "Pinched or crushed fingers",
        "persons": ("user", "caregiver", "bystander"),
        "initial": (3, 2, 2, 1),
        "controls": [
            _c(
                DESIGN,
                "3D-printed covers over the main actuators (§4.4)",
                evidence="design review §4.4",
            ),
            _c(GUARD, "Emergency-stop button within reach of user and caregiver", "SF-ESTOP"),
            _c(INFO, "Warning labels at the pinch points"),
        ],
        "residual": (2, 1, 1, 1),
        "rationale": "",
    },
    {
        "id": "HZ-006",
        "title": "Control-unit heating",
        "category": HazardCategory.THERMAL,
        "situation": "Drivers and power supply in the control tower heat up in continuous use",
        "harm": "Burn on touching the tower; component damage",
        "persons": ("user", "caregiver"),
        "initial": (2, 2, 2, 1),
        "controls": [
            _c(
                DESIGN,
                "Heat dissipation design of the five-layer control tower (§4.8)",
                evidence="150 cycles under 10 kg: 28–33 °C inside the control unit (§6.2)",
            ),
            _c(GUARD, "Control-unit and driver temperatures: warning, then stop", "SF-THERMAL"),
        ],
        "residual": (1, 3, 1, 1),
        "rationale": "",
    },
    {
        "id": "HZ-007",
        "title": "Mains electricity (AC 100 V)",
        "category": HazardCategory.ELECTRICAL,
        "situation": "Contact with live parts of the supply, damaged cable, liquid on the seat",
        "harm": "Electric shock",
        "persons": ("user", "caregiver", "maintainer"),
        "initial": (4, 1, 2, 3),
        "controls": [
            _c(
                DESIGN,
                "Mains confined to the power-supply layer; 24 V / 5 V to motors and "
                "controllers (§4.8); waterproof seat fabric (§4.4)",
                evidence="design review §4.4, §4.8",
            ),
            _c(INFO, "Maintenance instructions: disconnect mains before opening the tower"),
        ],
        "residual": (3, 1, 1, 1),
        "rationale": "Electrical design to the household-appliance practice; severity of a "
        "shock cannot be reduced further, the probability is managed by enclosure and "
        "instructions.",
    },
    {
        "id": "HZ-008",
        "title": "The user falls when standing, without a harness",
        "category": HazardCategory.ROBOT_MOTION,
        "situation": "The user loses balance at buttock release or in the standing posture; "
        "nothing holds the trunk",
        "harm": "Fall, fracture",
        "persons": ("user",),
        "initial": (4, 3, 2, 3),
        "controls": [
            _c(
                DESIGN,
                "The seat follows the natural standing-up trajectory with the centre of "
                "gravity near the thrust axis at buttock release (§3.3)",
                evidence="trajectory reproduction within about 4 % (§6.1)",
            ),
            _c(GUARD, "A user must be seated (load cell) before standing starts", "SF-SEATLOAD"),
            _c(INFO, "Use only with a caregiver present; handrail recommended"),
        ],
        "residual": (3, 1, 1, 1),
        "rationale": "A harness is outside the concept of a non-wearable device; supervision "
        "by a caregiver is the practicable measure.",
    },
    {
        "id": "HZ-009",
        "title": "Users outside 140–190 cm or above 80 kg",
        "category": HazardCategory.ERGONOMIC,
        "situation": "Actuator stroke or thrust not sufficient for the user's body (§3.3, §4.2)",
        "harm": "Incomplete rise, strained knees, stall mid-motion",
        "persons": ("user",),
        "initial": (3, 2, 3, 1),
        "controls": [
            _c(
                DESIGN,
                "Shank link adjustable 340–440 mm and ankle spacers 0/13/27/41 mm (§3.3, "
                "§4.3); eligibility check when fitting the device",
                evidence="device fitting (eligibility)",
            ),
            _c(GUARD, "Seat load above the design limit refuses to start", "SF-SEATLOAD"),
            _c(GUARD, "Actuators kept inside their soft stroke windows", "SF-STROKE"),
            _c(INFO, "Eligible heights and weight stated in the instructions"),
        ],
        "residual": (2, 1, 1, 1),
        "rationale": "",
    },
    {
        "id": "HZ-010",
        "title": "Unexpected start or restart",
        "category": HazardCategory.START_RESTART,
        "situation": "Motion resumes after a reset, a fault or the return of power without a "
        "new command",
        "harm": "User caught unprepared, loses balance",
        "persons": ("user", "caregiver"),
        "initial": (3, 2, 2, 3),
        "controls": [
            _c(
                DESIGN,
                "Motion only on the operation switch (§4.5); a reset lands in a safe state "
                "that asks for a new command",
                evidence="supervisor state machine design",
            ),
            _c(
                GUARD,
                "No restart by itself after power returns; acknowledgement required",
                "SF-POWERLOSS",
            ),
            _c(GUARD, "Latched emergency stop", "SF-ESTOP"),
        ],
        "residual": (2, 1, 2, 1),
        "rationale": "Restart needs an operator action by design; the residual covers a "
        "mistaken operator command.",
    },
    {
        "id": "HZ-011",
        "title": "Loosening fixings with repeated use",
        "category": HazardCategory.DURABILITY,
        "situation": "Screws of the seat structure loosen over many cycles (30–200 a day)",
        "harm": "Seat or link gives way under the user",
        "persons": ("user",),
        "initial": (3, 2, 2, 3),
        "controls": [
            _c(
                DESIGN,
                "Structure and fixings sized for repeated use",
                evidence="150 cycles under 10 kg and about 30 subjects without loosening (§6.2)",
            ),
            _c(INFO, "Periodic inspection of fixings in the maintenance schedule"),
        ],
        "residual": (2, 1, 1, 1),
        "rationale": "",
    },
    {
        "id": "HZ-012",
        "title": "Control-loop or communication failure keeps the seat moving",
        "category": HazardCategory.CONTROL_FAILURE,
        "situation": "A missed 10 ms deadline, a driver timeout or stale feedback while moving",
        "harm": "Seat moves past the intended posture",
        "persons": ("user",),
        "initial": (3, 2, 2, 3),
        "controls": [
            _c(
                GUARD,
                "Loop deadlines, driver timeouts and stale feedback end in a protective stop; "
                "the systemd watchdog is fed only by a healthy loop",
                "SF-WATCHDOG",
            ),
            _c(GUARD, "Commanded versus feedback position per axis", "SF-FOLLOWING"),
            _c(
                GUARD,
                "Every reading checked in the tick it is read: non-finite, out-of-range, frozen "
                "or stale feedback ends in a protective stop; an absent sensor is declared",
                "SF-FEEDBACK",
            ),
        ],
        "residual": (2, 1, 2, 1),
        "rationale": "Two independent monitors stop the motion; a hardware watchdog on the "
        "drivers would be the further measure.",
    },
    {
        "id": "HZ-013",
        "title": "Actuator driven beyond its stroke",
        "category": HazardCategory.MECHANICAL,
        "situation": "A schedule or a fault drives an actuator into its mechanical stopper",
        "harm": "Sudden stop jolts the user; link damage",
        "persons": ("user",),
        "initial": (3, 2, 2, 1),
        "controls": [
            _c(DESIGN, "Mechanical stoppers (§4.6)", evidence="design review §4.6"),
            _c(GUARD, "Soft stroke windows inside the stoppers: refuse or stop", "SF-STROKE"),
        ],
        "residual": (2, 1, 1, 1),
        "rationale": "",
    },
    {
        "id": "HZ-014",
        "title": "Lost steps make the seat leave its trajectory",
        "category": HazardCategory.ROBOT_MOTION,
        "situation": "Feed-forward pulse control (§7) loses steps under load; the seat "
        "deviates from the planned path",
        "harm": "Unnatural movement, strain on knees",
        "persons": ("user",),
        "initial": (2, 3, 2, 1),
        "controls": [
            _c(GUARD, "Following error per axis with a speed-dependent window", "SF-FOLLOWING"),
        ],
        "residual": (1, 3, 2, 1),
        "rationale": "",
    },
    {
        "id": "HZ-015",
        "title": "Ankles and knees not aligned with the robot's joints",
        "category": HazardCategory.ERGONOMIC,
        "situation": "The user sits off-centre so that knee and ankle do not match the link "
        "joints (§4.5)",
        "harm": "Knee forced, discomfort",
        "persons": ("user",),
        "initial": (3, 3, 2, 1),
        "controls": [
            _c(
                DESIGN,
                "Ankle spacers adjust the ankle height to the user (§4.3)",
                evidence="design review §4.3",
            ),
            _c(INFO, "Instruction: align ankles and knees with the joint centres before starting"),
        ],
        "residual": (2, 2, 1, 1),
        "rationale": "Alignment depends on the user and caregiver; sensing foot position is a "
        "future measure.",
    },
]


# ISO 12100 §5.4–5.5 items per hazard: task, hazard zone, hazardous event (EXAMPLE readings
# of the paper, to be reviewed like the rest).
_ISO: dict[str, tuple[str, str, str]] = {
    "HZ-001": ("rising from the seat", "seat and main actuators", "one side lags: the seat tilts"),
    "HZ-002": ("standing, supported", "seat under the user", "supply lost: the seat sinks"),
    "HZ-003": ("rising or sitting", "four-bar linkage", "the linkage reaches a singular posture"),
    "HZ-004": ("standing at full extension", "sub-actuator, seat front", "the seat drops forward"),
    "HZ-005": ("any motion; cleaning", "links, seat-frame gaps", "a hand or finger is caught"),
    "HZ-006": ("long sessions", "control-unit housing", "the housing gets hot"),
    "HZ-007": ("plugging in; maintenance", "mains inlet, power supply", "a live part is touched"),
    "HZ-008": ("standing without a harness", "around the seat", "the user loses balance"),
    "HZ-009": ("first use by a new user", "seat, ankle and knee pads", "the body does not fit"),
    "HZ-010": ("sitting down, being helped", "whole mechanism", "motion starts unexpectedly"),
    "HZ-011": ("repeated daily use", "fixings of frame and links", "a fixing loosens"),
    "HZ-012": ("any motion", "control computer and bus", "the seat keeps moving"),
    "HZ-013": ("rising or sitting", "actuator end stops", "an actuator runs past its stroke"),
    "HZ-014": ("rising or sitting", "stepper drives", "the seat leaves its path"),
    "HZ-015": ("getting seated, setting up", "ankle and knee joints", "joints are misaligned"),
}
EXAMPLE_SOURCES = "EXAMPLE: the paper (§4–6) and the prototype's bench tests"
EXAMPLE_UNCERTAINTY = "EXAMPLE: one prototype, healthy subjects; frequencies are estimates"

EXAMPLE_LIMITS = MachineLimits(
    intended_use="EXAMPLE: helps one seated adult stand up and sit down at home or in care, "
    "with a caregiver present (§1–2)",
    foreseeable_misuse="EXAMPLE: used as a lift or a walker, by two people at once, by a user "
    "outside 140–190 cm or over 80 kg, without the caregiver, with a child climbing on it",
    use="EXAMPLE: users 140–190 cm, up to 80 kg, able to hold the handles; a caregiver sets "
    "the robot up; modes: assist, slow return, maintenance",
    space="EXAMPLE: a level floor with 1 m free in front and 0.5 m at the sides; the seat "
    "travels about 0.5 m up and forward",
    time="EXAMPLE: 150 cycles verified (§6.2); fixings inspected monthly; design life to be set",
    classification="EXAMPLE: a personal care robot, physical assistant type (ISO 13482), for "
    "daily standing-up at home or in care; not medical electrical equipment for rehabilitation "
    "(IEC 80601-2-78), as it makes no therapeutic claim and is not used under medical "
    "supervision; to be revisited if it is offered to clinics for rehabilitation",
)


def _scores(method: RiskMethod, sheet: tuple[int, int, int, int]) -> Estimate:
    """Sheet scores (S, F, Ps, A); for another method an illustrative mapping by column name."""
    s, f, ps, a = sheet
    if method.columns == ("severity", "frequency", "probability", "avoidance"):
        keys = [scale.key for scale in method.scales]
        return Estimate(scores=dict(zip(keys, (s, f, ps, a), strict=True)))
    values: dict[str, int] = {}
    for scale in method.scales:
        wanted = s if scale.column == "severity" else math.ceil((f + ps + a - 2) / 2)
        values[scale.key] = min(scale.scores, key=lambda x: (abs(x - wanted), x))
    return Estimate(scores=values)


def example_hazards(method: RiskMethod) -> list[HazardDraft]:
    """The example register as drafts under the given method (marked as an example)."""
    drafts = []
    for item in _ITEMS:
        data = dict(item)
        data["initial"] = _scores(method, item["initial"])
        data["residual"] = _scores(method, item["residual"])
        task, zone, event = _ISO[item["id"]]
        data.update(
            task=f"EXAMPLE: {task}",
            hazard_zone=f"EXAMPLE: {zone}",
            hazardous_event=f"EXAMPLE: {event}",
            data_sources=EXAMPLE_SOURCES,
            uncertainty=EXAMPLE_UNCERTAINTY,
        )
        drafts.append(HazardDraft.model_validate(data))
    return drafts
