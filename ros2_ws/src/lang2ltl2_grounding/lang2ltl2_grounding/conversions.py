"""The one place where lang2ltl2_msgs messages meet the grounding core's types."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped
from lang2ltl2_msgs.msg import CandidateList as CandidateListMsg
from lang2ltl2_msgs.msg import GroundedLTL as GroundedLTLMsg
from lang2ltl2_msgs.msg import LandmarkCandidate as LandmarkCandidateMsg
from lang2ltl2_msgs.msg import SpatialPredicate as SpatialPredicateMsg
from lang2ltl2_msgs.msg import SymbolGrounding as SymbolGroundingMsg
from lang2ltl2_msgs.srv import (
    GroundReferringExpressions,
    GroundSpatialPredicate,
    RecognizeSpatialReferences,
    TranslateLifted,
)

from lang2ltl2_grounding.core.types import (
    Candidate,
    GroundingResult,
    LiftedCommand,
    SpatialPredicate,
    SymbolGrounding,
    Translation,
)

__all__ = [
    "candidate_from_msg",
    "candidate_list_to_msg",
    "candidate_to_msg",
    "candidates_from_msg",
    "grounded_ltl_msg",
    "grounding_from_msg",
    "grounding_to_msg",
    "lifted_command_from_response",
    "predicate_from_msg",
    "predicate_to_msg",
    "predicates_from_msg",
    "predicates_to_msg",
    "rank_request",
    "ranked_candidates_from_response",
    "recognize_request",
    "robot_xy_from_pose",
    "spg_request",
    "symbol_grounding_from_msg",
    "symbol_grounding_to_msg",
    "translate_request",
    "translation_from_response",
]


# --- SRER / REG / SPG types (spatial predicates, candidates, symbol groundings) -------------

def predicate_to_msg(predicate: SpatialPredicate) -> SpatialPredicateMsg:
    """Return the message of a spatial predicate."""
    return SpatialPredicateMsg(
        symbol=predicate.symbol,
        expression=predicate.expression,
        relation=predicate.relation,
        figure=predicate.figure,
        grounds=list(predicate.grounds),
    )


def predicate_from_msg(message: SpatialPredicateMsg) -> SpatialPredicate:
    """Return the spatial predicate of a message."""
    return SpatialPredicate(
        symbol=message.symbol,
        expression=message.expression,
        relation=message.relation,
        figure=message.figure,
        grounds=tuple(message.grounds),
    )


def candidate_to_msg(candidate: Candidate) -> LandmarkCandidateMsg:
    """Return the message of one scored landmark."""
    return LandmarkCandidateMsg(landmark_id=candidate.landmark_id, score=float(candidate.score))


def candidate_from_msg(message: LandmarkCandidateMsg) -> Candidate:
    """Return the scored landmark of a message."""
    return Candidate(landmark_id=message.landmark_id, score=float(message.score))


def candidate_list_to_msg(expression: str, candidates: Iterable[Candidate]) -> CandidateListMsg:
    """Return the ranked candidates of one phrase as a CandidateList message."""
    return CandidateListMsg(
        expression=expression, candidates=[candidate_to_msg(c) for c in candidates]
    )


def candidates_from_msg(message: CandidateListMsg) -> list[Candidate]:
    """Return the candidates of a CandidateList message, in its order."""
    return [candidate_from_msg(c) for c in message.candidates]


def grounding_to_msg(grounding: SymbolGrounding) -> SymbolGroundingMsg:
    """Return the message of a symbol grounding."""
    return SymbolGroundingMsg(
        symbol=grounding.symbol,
        expression=grounding.expression,
        landmark_id=grounding.landmark_id,
        score=float(grounding.score),
        candidates=[candidate_to_msg(c) for c in grounding.candidates],
        alternatives=[candidate_to_msg(c) for c in grounding.alternatives],
    )


def grounding_from_msg(message: SymbolGroundingMsg) -> SymbolGrounding:
    """Return the symbol grounding of a message."""
    return SymbolGrounding(
        symbol=message.symbol,
        expression=message.expression,
        landmark_id=message.landmark_id,
        score=float(message.score),
        candidates=tuple(candidate_from_msg(c) for c in message.candidates),
        alternatives=tuple(candidate_from_msg(c) for c in message.alternatives),
    )


def predicates_to_msg(predicates: Iterable[SpatialPredicate]) -> list[SpatialPredicateMsg]:
    """Return the messages of several spatial predicates, in order."""
    return [predicate_to_msg(p) for p in predicates]


def predicates_from_msg(messages: Sequence[SpatialPredicateMsg]) -> list[SpatialPredicate]:
    """Return the spatial predicates of several messages, in order."""
    return [predicate_from_msg(m) for m in messages]


#: Names the orchestrator uses for the SymbolGrounding conversions.
symbol_grounding_to_msg = grounding_to_msg
symbol_grounding_from_msg = grounding_from_msg


# --- (further conversions of the grounding package go below this line) ---------------------

# --- The orchestrator's calls of the module nodes (requests out, core types back) ----------


def recognize_request(command: str) -> RecognizeSpatialReferences.Request:
    """Return the srer request for a (validated) command."""
    return RecognizeSpatialReferences.Request(command=command)


def lifted_command_from_response(
    command: str, response: RecognizeSpatialReferences.Response
) -> LiftedCommand:
    """Return the lifted command of a successful srer response to ``command``."""
    return LiftedCommand(
        command=command,
        lifted_command=response.lifted_command,
        predicates=tuple(predicates_from_msg(response.predicates)),
    )


def translate_request(lifted_command: str) -> TranslateLifted.Request:
    """Return the lt request for a lifted command."""
    return TranslateLifted.Request(lifted_command=lifted_command)


def translation_from_response(response: TranslateLifted.Response) -> Translation:
    """Return the translation of a successful lt response."""
    return Translation(lifted_ltl=response.lifted_ltl, confidence=float(response.confidence))


def rank_request(expressions: Sequence[str], top_k: int) -> GroundReferringExpressions.Request:
    """Return the reg request ranking every phrase of a command in one batch."""
    return GroundReferringExpressions.Request(expressions=list(expressions), top_k=int(top_k))


def ranked_candidates_from_response(
    response: GroundReferringExpressions.Response,
) -> list[list[Candidate]]:
    """Return the candidates of each phrase of a successful reg response, in order."""
    return [candidates_from_msg(result) for result in response.results]


def spg_request(
    predicate: SpatialPredicate,
    figure_candidates: Sequence[Candidate],
    ground_candidates: Sequence[Sequence[Candidate]],
    robot_xy: tuple[float, float],
) -> GroundSpatialPredicate.Request:
    """Return the spg request for one predicate, its REG candidates and the robot position."""
    return GroundSpatialPredicate.Request(
        predicate=predicate_to_msg(predicate),
        figure_candidates=candidate_list_to_msg(
            predicate.figure or predicate.expression, figure_candidates),
        ground_candidates=[
            candidate_list_to_msg(phrase, candidates)
            for phrase, candidates in zip(predicate.grounds, ground_candidates, strict=True)
        ],
        robot_position=Point(x=float(robot_xy[0]), y=float(robot_xy[1])),
    )


def robot_xy_from_pose(message: PoseStamped) -> tuple[float, float]:
    """Return the robot's map-frame position (x, y) of a pose message."""
    return (float(message.pose.position.x), float(message.pose.position.y))


# --- The orchestrator: a whole grounding result as a GroundedLTL message ------------------


def grounded_ltl_msg(
    result: GroundingResult | None,
    *,
    command: str,
    error: str = "",
    stamp: Time | None = None,
    frame_id: str = "map",
    weakest_part: str = "",
) -> GroundedLTLMsg:
    """Return the GroundedLTL message of a grounding result, or of a failure (result None).

    A result brings its ``confidence`` and ``weakest_part``; a failure has confidence 0 and
    ``weakest_part`` the part that failed (a CommandRefusedError's, or "" when unknown).
    """
    message = GroundedLTLMsg(command=command, success=result is not None and not error,
                             error=error, weakest_part=weakest_part)
    message.header.frame_id = frame_id
    if stamp is not None:
        message.header.stamp = stamp
    if result is not None:
        message.lifted_command = result.lifted_command
        message.lifted_ltl = result.lifted_ltl
        message.ltl = result.ltl
        message.spatial_predicates = predicates_to_msg(result.predicates)
        message.groundings = [grounding_to_msg(g) for g in result.groundings]
        message.map_name = result.map_name
        message.confidence = float(result.confidence)
        message.weakest_part = result.weakest_part
    return message
