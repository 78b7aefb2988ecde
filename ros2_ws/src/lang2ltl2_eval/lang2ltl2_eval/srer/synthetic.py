"""Synthetic training commands for the SRER role tagger.

A command is made from a lifted utterance of the Lang2LTL dataset ("go to a then b, always
avoid c") by filling each symbol with a referring expression (RE) whose every token carries
its role (:mod:`lang2ltl2_grounding.core.srer.roles`): figure, relation, ground, or filler.
REs are landmark names of the OSM city files ("Panera Bread"), names of the shapes shops and
places have, many with relation words in them ("Cafe by the Sea", "Bar Near Me", "North
Market"), kinds of place from the OSM tags with adjectives ("the busy chinese restaurant"),
objects with attributes ("the small red car"), and spatial REs built from those: a relation
phrasing of ``core/relations.py``, of the SRER lexicon, or an unlisted one ("a block from"),
often with a modifier ("slightly west of"), a relative clause or a participle between figure
and relation ("the van that is parked behind the school", "the scooter standing next to the
gym"), "between" with two grounds, and figure-less ones ("the east of the station"). The same
symbol gets the same RE everywhere. A quarter of the commands join two utterances, so 1 to 5
expressions a command. Some commands get conversational framing whose noun phrases are no
places (filler): an errand instead of "go to" ("pick up the parcel at"), other words for
"avoid" and "visit" ("steer clear of", "keep an eye on"), a reason before the task, a purpose
or aside after a place, a remark after the task (``_ERRAND_FRAMES`` and the tables after it);
and some relations are made-up words before a preposition ("glorbed past"), still tagged as
relation words.

The held-out split holds out some lifted utterances, some cities' landmark names and some
object nouns. The SRER dev set (``data/dev_commands.jsonl``) is written by hand, apart from
this generator, and never trained on.
"""

from __future__ import annotations

import ast
import csv
import json
import random
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from lang2ltl2_grounding.core.relations import RELATION_PHRASES
from lang2ltl2_grounding.core.srer.lexicon import EXTRA_RELATION_PHRASES
from lang2ltl2_grounding.core.srer.text import TOKEN_PATTERN
from lang2ltl2_grounding.core.types import LIFTED_SYMBOLS

__all__ = [
    "HELD_OUT_CITIES",
    "HELD_OUT_FILE",
    "Example",
    "SyntheticGenerator",
    "load_cities",
    "load_lifted_utterances",
    "split_utterances",
]

#: The held-out commands the shipped tagger's accuracy is measured on (``train.main`` writes
#: them; ``test_srer_held_out.py`` scores the whole recognizer on them).
HELD_OUT_FILE = Path(__file__).resolve().parent / "data" / "held_out.jsonl"
#: Cities whose landmark names are never used in training (Boston: the bundled demo map).
HELD_OUT_CITIES: tuple[str, ...] = ("boston", "chicago_2", "denver_1", "san_diego_2", "columbus_1")

_COLORS = (
    "red", "blue", "green", "white", "black", "yellow", "gray", "grey", "brown", "orange",
    "silver", "purple", "pink", "dark", "light blue", "dark green",
)
_SIZES = ("big", "small", "large", "tall", "little", "old", "new", "wooden", "metal", "parked",
          "round", "tiny", "huge", "short")
_OBJECTS = (
    "car", "bicycle", "bike", "bench", "tree", "fire hydrant", "trash can", "mailbox",
    "lamp post", "statue", "fountain", "sign", "stop sign", "door", "chair", "table", "couch",
    "truck", "van", "bus", "motorcycle", "scooter", "traffic light", "street light", "pole",
    "planter", "flower pot", "umbrella", "tent", "kiosk", "booth", "stairs", "staircase",
    "elevator", "desk", "sofa", "refrigerator", "printer", "plant", "box", "crate", "barrel",
    "dumpster", "recycling bin", "post box", "phone booth", "parking meter", "bollard", "gate",
    "fence", "wall", "mural", "flag", "banner", "awning", "window", "entrance", "exit",
    "vending machine", "water fountain", "picnic table", "bus shelter", "bike rack", "cone",
    "traffic cone", "ladder", "cart", "stroller", "dog", "sculpture", "tower", "bridge",
    "monument", "pillar", "arch", "garage door", "shed", "boat", "food truck", "taxi", "sedan",
    "pickup truck", "suv", "jeep", "cabinet", "shelf", "lamp", "tv", "whiteboard", "sink",
    # generic outdoor and indoor things, so that unseen nouns still read as places
    "beach", "lake", "river", "pond", "hill", "mountain", "forest", "garden", "lawn", "pier",
    "dock", "harbor", "bay", "shore", "cliff", "cave", "island", "waterfall", "meadow",
    "farm", "barn", "field", "trail", "path", "road", "street", "alley", "tunnel", "rooftop",
    "balcony", "porch", "patio", "courtyard", "fountain square", "statue garden", "sky bridge",
    "living room", "bedroom", "hallway", "corridor", "basement", "attic", "closet", "garage",
    "front door", "back door", "window seat", "fireplace", "bookshelf", "armchair", "bed",
    "oven", "microwave", "fridge", "washing machine", "coat rack", "trash bin", "copier",
    "robot dock", "charging station", "loading dock", "helipad", "runway", "platform", "tent",
    "flagpole", "water tower", "antenna", "billboard", "scoreboard", "goal post", "swing",
    "slide", "sandbox", "carousel", "ferris wheel", "lighthouse", "windmill", "silo",
)
#: Object nouns never used in training (a held-out generalization check).
HELD_OUT_OBJECTS: tuple[str, ...] = (
    "bicycle", "mailbox", "statue", "scooter", "planter", "kiosk", "dumpster", "sculpture",
    "sedan", "whiteboard", "bollard", "awning",
)
_PLACE_KINDS = (
    "bakery", "cafe", "coffee shop", "bank", "pharmacy", "gas station", "post office",
    "hospital", "library", "school", "museum", "park", "playground", "parking lot", "bus stop",
    "hotel", "restaurant", "bar", "pub", "supermarket", "grocery store", "bookstore", "gym",
    "church", "theater", "theatre", "cinema", "clinic", "police station", "fire station",
    "train station", "subway station", "laundromat", "barber shop", "salon", "florist",
    "pizza place", "burger joint", "ice cream shop", "deli", "diner", "food court", "mall",
    "market", "store", "shop", "office building", "apartment building", "tower", "building",
    "house", "garage", "warehouse", "stadium", "court", "field", "plaza", "square", "corner",
    "intersection", "crosswalk", "kitchen", "lobby", "hallway", "office", "classroom", "lab",
    "conference room", "bathroom", "restroom", "dorm", "dormitory", "college", "university",
    "embassy", "atm", "hair salon", "nail salon", "convenience store", "liquor store",
    "clothing store", "shoe store", "pet store", "toy store", "hardware store", "car wash",
    "dentist", "vet", "movie theater", "art gallery", "bike shop", "tea house", "noodle shop",
    "sushi place", "steakhouse", "taco stand", "food stand", "hot pot restaurant",
)
_KIND_ADJECTIVES = ("", "", "", "", "big", "small", "new", "old", "nearest", "local", "busy",
                    "crowded", "quiet", "famous", "little", "open", "closed")
_DETERMINERS = ("the", "the", "the", "the", "the", "a", "a", "that", "this", "the")
_CONJUNCTIONS = (
    ", and ", " and ", ". ", ", then ", " and then ", "; ", ", also ", ". also ", " while ",
    ", but ", " but ", ". then ", ", and also ", ", ", ". after that, ", ", after that ",
)
_PREFIXES = ("please ", "robot, ", "hey robot, ", "can you ", "i want you to ", "now ",
             "ok, ", "spot, ", "could you ", "you should ", "i need you to ", "first, ",
             "alright, ", "would you ", "go ahead and ")
_SUFFIXES = (".", "!", " please", ".", " now", "?", " thanks", ", thank you.")
_STREET_ABBREVIATIONS = (("Street", "St"), ("Avenue", "Ave"), ("Boulevard", "Blvd"),
                         ("Road", "Rd"), ("Drive", "Dr"))
# Motion verbs swapped in for "go to" / "visit" now and then, so unseen verbs do not hide REs.
_MOTION_VERBS = (
    "fly to", "walk to", "drive to", "run to", "head to", "navigate to", "move to",
    "proceed to", "travel to", "get to", "go over to", "make your way to", "hurry to",
    "roll to", "stroll to", "swing by", "stop at", "approach", "reach", "find", "check out",
    "inspect", "patrol", "explore", "search", "go near", "come to", "return to", "stop by",
    "pass by", "drop by", "head over to", "go towards", "pull up at", "wait at", "park at",
    "go find", "look for", "take me to", "bring me to", "deliver this to", "visit",
)
# Conversational framing: words around the task that name things which are not places to go
# (an errand's object, a reason, the listener), all filler. A tagger trained only on the
# dataset's templates reads every noun phrase of a command as a place ("pick up the parcel
# at X": "the parcel"); these teach it where a place stands in a sentence and where not.
# Written for the generator, apart from every evaluation set; none holds a lone symbol
# letter (a, b, c, ...), as errand frames go into the lifted utterance before it is filled.
_ERRAND_FRAMES = (
    "pick up the parcel at", "drop off the mail at", "grab some coffee at", "buy milk at",
    "get me some water from", "return the books to", "bring the keys to", "take this letter to",
    "deliver the package to", "fetch my umbrella from", "collect the groceries from",
    "drop the box at", "pick up my order from", "take the trash to", "get some cash at",
    "bring my jacket to", "carry the boxes to", "leave the flowers at", "buy some bread at",
    "pick the kids up at", "grab lunch at", "return this tray to", "mail the letters at",
    "start at", "begin at", "start the tour at", "kick off at", "start the patrol at",
    "end up at", "finish at", "wrap up at", "end the tour at", "stop off at", "pop into",
    "pop over to", "duck into", "stop in at", "swing past", "circle back to",
    "come back to", "check on", "look in on", "hit", "do laps around", "head on over to",
    "make the run to", "get yourself to", "show me", "take the guests to", "walk the dog to",
    "escort the visitor to", "go and see", "look over", "go check", "run over to",
)
# Ways to say "avoid" / "do not go to" (the dataset's words), swapped in now and then.
_AVOID_FRAMES = (
    "steer clear of", "stay clear of", "keep clear of", "keep away from", "stay out of",
    "never set foot in", "keep off", "give wide berth to", "keep your distance from",
    "stay well away from", "steer well clear of", "do not go near", "skip", "bypass",
    "stay the heck away from", "never step into", "keep out of",
)
# Ways to say "visit" that watch or guard a place.
_WATCH_FRAMES = (
    "keep an eye on", "watch over", "look after", "guard", "check in on", "monitor",
    "keep tabs on", "patrol around", "keep watch over",
)
# A reason or a remark before the task (filler), ending where the task starts.
_CONTEXT_LEADS = (
    "i'm out of cash, so ", "it is getting late. ", "your battery is low, so ",
    "the boss wants a report, so ", "i need some groceries. ", "we're expecting a delivery. ",
    "listen up, ", "okay robot, here's the plan: ", "here is your task for today: ",
    "the weather is nice today, so ", "i left my phone somewhere. ", "we have guests coming, ",
    "quick errand: ", "for today's patrol, ", "mission: ", "new task. ", "change of plans: ",
    "so, ", "i'm starving. ", "the manager asked for this: ", "my friend needs help. ",
    "the power is out at home, so ", "this is important: ", "when you're ready, ",
    "i have a list for you. ", "don't forget the umbrella. ", "the streets are busy today. ",
    "it's your first day, so ", "the inspection is today. ", "hi there! ", "good morning. ",
    "i need money. ", "we ran out of coffee. ", "the client is waiting. ",
    "your route for the evening: ", "to keep the neighbourhood safe, ",
    "umm so basically ", "okay so ", "so yeah, ", "well, ", "you know what, ",
    "little errand run: ", "shopping trip: ", "night patrol: ", "hey! ", "hello! ",
    "i'd like you to ", "i'd love it if you could ", "could you please ", "if possible, ",
)
# A purpose or remark right after a place (filler): not itself a place.
_AFTERTHOUGHTS = (
    "to get some cash", "to pick up my order", "to grab lunch", "for a coffee",
    "for the meeting", "to check the lights", "to say hi", "to buy some bread",
    "so i can get money", "because i need stamps", "to take some pictures",
    "to drop the letters", "to look around", "for a few minutes", "for a quick break",
    "to recharge", "to meet my friend", "for the package", "with the groceries",
    "and wave at the staff", "to see if it's open", "with your camera on",
    "to check the doors", "for the keys", "to count the people", "for some fresh air",
    "to pay the bill", "to return the jacket", "for a refill", "to fetch the mail",
    "if it's open", "on your way", "as fast as you can", "carefully", "quietly",
    "at a slow pace", "with the lights on", "for me", "for the team",
    "(that one's mine)", "(the one with the sign)", "(you know the one)", "(my favourite)",
    "- the usual one", ", like,", ", you know,", ", i guess,", "(it's important)",
)
# A remark after the whole task (filler; added as tokens, so it may hold the article "a").
_CLOSINGS = (
    " and report back", " and take some photos", ", that would be great", " if you don't mind",
    " as soon as you can", ", thanks a lot", ". the battery should last", ", and be careful",
    " the whole time", " the entire time", " all day long", " in a bit", ". have a nice day",
    "? that's a big help", ". the boss will be happy", " for a while", ". much appreciated!",
    ". i'll be waiting", ", and mind the traffic", ". good luck", " for the inspection",
    ", then report to me", ". that's all for today", " and stay safe",
    " - any order is fine", " - no rush", " - strictly in that order", " - that's it",
    " - thanks!", ", like, forever", " over and over", " - no skipping",
)
# How often a command gets each framing.
_FRAMING_RATES = {"errand": 0.12, "avoid": 0.3, "lead": 0.1, "afterthought": 0.1,
                  "closing": 0.06}
#: Longer commands are drawn again (joined utterances can get very long).
MAX_TOKENS = 80

# Words between a figure and its relation: relative clauses and participles (filler).
_CLAUSES = (
    "that is", "which is", "that's", "that sits", "which sits", "that stands", "which stands",
    "standing", "sitting", "located", "situated", "placed", "positioned", "parked", "found",
    "lying", "waiting", "resting", "that is located", "which is situated", "that you see",
    "that can be found", "that lies", "that is parked", "which was parked", "you see",
    "that's sitting", "that's located", "that is found", "that was left", "left", "set",
    "which lies", "that has been parked", "which is placed", "that is standing", "built",
    "that was built", "sitting right", "which you can see", "that's been placed", "kept",
    "that is set", "seen", "which is found", "that we saw", "i mentioned", "that i mentioned",
    "that stays", "stationed", "that is stationed", "there", "over there", "which stays",
    "that remains", "that sits there", "that is there", "that are", "which are", "put",
)
# Words before a relation that modify it without changing it (filler).
_MODIFIERS = (
    "slightly", "just", "directly", "immediately", "somewhat", "roughly", "a bit", "a little",
    "a little bit", "almost", "exactly", "straight", "a few meters", "a few steps", "mostly",
    "very", "really", "pretty much", "about", "approximately", "a short distance", "some way",
    "far", "a tad", "precisely", "more or less", "kind of", "ten meters", "20 m", "a block",
)
# Relation phrasings that neither lexicon lists (their span is still a relation to find; the
# recognizer maps them by embedding similarity).
_UNLISTED_RELATIONS = (
    "a block from", "two blocks from", "a short drive from", "on the far side of",
    "along the edge of", "diagonally across from", "catty-corner to", "downhill from",
    "upstream of", "in the shadow of", "on the outskirts of", "within sight of", "just past",
    "beyond", "past", "on the corner by", "at the edge of", "down the lane from",
    "at the foot of", "a stone's throw away from", "on the near side of", "off to the side of",
    "on the western flank of", "at the northern tip of", "a little down from",
    "in the lee of", "round the corner from", "on the heels of", "just shy of",
)
# The prepositions that end a made-up relation phrase (``_unknown_relation_phrase``).
_UNKNOWN_RELATION_ENDS = ("to", "from", "of", "under", "past", "by", "near", "over",
                          "across", "beyond", "with", "at", "beside", "around", "toward")
_FIGURELESS_RELATIONS = (
    "the {d} of", "the {d} side of", "the {d}ern side of", "the {d} end of", "the {d}ern part of",
)
_FIGURELESS_SIDES = (
    "the left of", "the right of", "the left side of", "the right side of", "the front of",
    "the back of", "the rear of", "the left-hand side of", "the right hand side of",
    "the far side of", "the front side of", "the back side of", "the other side of",
)
# Name shapes with relation words in them (the whole name is the figure or ground).
_NAME_NOUNS = (
    "Sea", "Park", "Bay", "River", "Lake", "Station", "Square", "Bridge", "Market", "Harbor",
    "Hill", "Garden", "Green", "Corner", "Mill", "Pier", "Shore", "Tower", "Gate", "Creek",
    "Wharf", "Common", "Plaza", "Grove", "Valley", "Field", "Falls", "Docks", "Sound", "Bend",
)
_NAME_KINDS = (
    "Cafe", "Bar", "Grill", "Bistro", "Inn", "Hotel", "Diner", "Pub", "Tavern", "Bakery",
    "Books", "Pizza", "Kitchen", "Deli", "Lounge", "Salon", "Market", "Eatery", "Coffee",
    "Brewing", "Tacos", "Noodles", "Dental", "Fitness", "Cleaners", "Motel", "Suites",
)
_NAME_TEMPLATES = (
    "{K} by the {N}", "{K} at the {N}", "{K} Near Me", "{K} near the {N}", "The {N} Next Door",
    "{K} Next Door", "North {N}", "South {N} {K}", "East {N}", "West {N} {K}", "{N} East",
    "{K} on the {N}", "{K} Across the {N}", "Behind the {N}", "{K} Behind the {N}",
    "{K} Between the {N}s", "Left Bank {K}", "Right Side {K}", "{N} View {K}", "Northside {K}",
    "The {K} at {N}", "Bank of the {N}", "{K} of the {N}", "Southeast {N} {K}",
    "{K} by the {N} Side", "Top of the {N}", "{N} Front {K}", "{K} in Front", "Over the {N}",
    "Beyond the {N} {K}", "{K} Around the Corner", "{K} Close to Home", "{N}side {K}",
)


@dataclass(frozen=True)
class Example:
    """A synthetic command: its RE spans (token ranges), symbols and each token's role tag."""

    tokens: tuple[str, ...]
    #: (start, end) token ranges of the REs, end exclusive, in order.
    spans: tuple[tuple[int, int], ...]
    #: The symbol of each span.
    symbols: tuple[str, ...]
    #: One tag of ``core.srer.roles.ROLE_TAGS`` per token.
    tags: tuple[str, ...] = ()

    def to_json(self) -> str:
        """Return the example as one JSON line."""
        return json.dumps(
            {"tokens": list(self.tokens), "spans": [list(s) for s in self.spans],
             "symbols": list(self.symbols), "tags": list(self.tags)}
        )

    @staticmethod
    def from_json(line: str) -> Example:
        """Return the example of a JSON line written by :meth:`to_json`."""
        data = json.loads(line)
        return Example(tuple(data["tokens"]), tuple(tuple(s) for s in data["spans"]),
                       tuple(data["symbols"]), tuple(data.get("tags", ())))


def load_lifted_utterances(data_dir: Path) -> list[str]:
    """Return the lifted utterances of the dataset, with and without punctuation, distinct."""
    utterances: list[str] = []
    for name in ("symbolic_batch12_noperm.csv", "symbolic_batch12_noperm_pun.csv"):
        path = data_dir / name
        with path.open(newline="", encoding="utf-8") as handle:
            for row in csv.DictReader(handle):
                ast.literal_eval(row["props"])  # the file is well formed
                utterances.append(" ".join(row["utterance"].split()))
    return list(dict.fromkeys(utterances))


def split_utterances(utterances: Sequence[str], held_out_fraction: float = 0.15,
                     seed: int = 7) -> tuple[list[str], list[str]]:
    """Split utterances (grouped by their words without punctuation) into train / held out."""
    groups: dict[str, list[str]] = {}
    for utterance in utterances:
        key = " ".join(re.findall(r"\w+", utterance.lower()))
        groups.setdefault(key, []).append(utterance)
    keys = sorted(groups)
    random.Random(seed).shuffle(keys)
    cut = int(len(keys) * held_out_fraction)
    held_out = [u for key in keys[:cut] for u in groups[key]]
    train = [u for key in keys[cut:] for u in groups[key]]
    return train, held_out


def load_cities(data_dir: Path) -> dict[str, dict[str, dict[str, str]]]:
    """Return ``{city: {landmark name: tags}}`` of every OSM city file."""
    cities = {}
    for path in sorted((data_dir / "osm_landmarks").glob("*.json")):
        cities[path.stem] = json.loads(path.read_text(encoding="utf-8"))
    return cities


def _kind_phrases(tags: dict[str, str]) -> list[str]:
    """Return the ways to name a landmark by its kind: "supermarket", "chinese restaurant"."""
    kinds = []
    for key in ("shop", "amenity", "tourism", "leisure", "historic", "office", "building"):
        value = tags.get(key, "")
        if value and value not in ("yes", "no"):
            kind = value.replace("_", " ").split(";")[0].strip().lower()
            kinds.append(kind)
            cuisine = tags.get("cuisine", "").replace("_", " ").split(";")[0].strip().lower()
            if cuisine and key == "amenity":
                kinds.append(f"{cuisine} {kind}")
                kinds.append(f"{cuisine} place")
    return kinds


#: One piece of an RE: its text and the role of its tokens ("F", "R", "G" or "X").
Piece = tuple[str, str]


class SyntheticGenerator:
    """Draw synthetic commands from lifted utterances, landmark names and kinds.

    Args:
        utterances: lifted utterances to fill.
        names: landmark names to use as REs.
        kinds: kinds of place ("supermarket", "thai restaurant").
        objects: image-object nouns ("car", "bench").
        seed: random seed.
        streets: street names, for intersection-shaped names.

    """

    def __init__(self, utterances: Sequence[str], names: Sequence[str], kinds: Sequence[str],
                 objects: Sequence[str], seed: int = 0, streets: Sequence[str] = ()) -> None:
        self.utterances = list(utterances)
        self.names = list(names)
        self.streets = list(streets)
        self.kinds = list(kinds)
        self.objects = list(objects)
        self.random = random.Random(seed)
        by_relation: dict[str, list[str]] = {}
        for table in (RELATION_PHRASES, EXTRA_RELATION_PHRASES):
            for phrase, relation in table.items():
                by_relation.setdefault(relation, []).append(phrase)
        self.phrases_by_relation = {k: sorted(set(v)) for k, v in by_relation.items()}
        self.relations = sorted(by_relation)

    @classmethod
    def from_data(cls, data_dir: Path, part: str, seed: int = 0) -> SyntheticGenerator:
        """Return the generator of the ``"train"`` or ``"held_out"`` part of the data."""
        train_utterances, held_utterances = split_utterances(load_lifted_utterances(data_dir))
        cities = load_cities(data_dir)
        held = part == "held_out"
        names, kinds, streets = [], set(_PLACE_KINDS), set()
        for city, landmarks in cities.items():
            if (city in HELD_OUT_CITIES) != held:
                continue
            for name, tags in landmarks.items():
                names.append(name)
                kinds.update(_kind_phrases(tags))
                street = tags.get("addr:street", "")
                if street and " and " not in street:
                    streets.add(street)
        objects = [o for o in _OBJECTS if (o in HELD_OUT_OBJECTS) == held]
        if held:
            objects += [o for o in _OBJECTS if o not in HELD_OUT_OBJECTS][:10]
        utterances = held_utterances if held else train_utterances
        return cls(utterances, sorted(set(names)), sorted(kinds), objects, seed, sorted(streets))

    # -- referring expressions ---------------------------------------------------------------
    def _street(self) -> str:
        street = self.random.choice(self.streets)
        if self.random.random() < 0.6:
            for long, short in _STREET_ABBREVIATIONS:
                street = re.sub(rf"\b{long}\b", short, street)
        return street

    def _composed_name(self) -> str:
        """Return a name of the shapes OSM names often have: intersections, "X - Y", "X's"."""
        roll = self.random.random()
        if self.streets and roll < 0.35:
            first, second = self._street(), self._street()
            joint = self.random.choice((" @ ", " & ", " and ", " at ", " / "))
            if joint == " and " and self.random.random() < 0.5:
                first = re.sub(r"\s+\S+$", "", first)
                second = re.sub(r"\s+\S+$", "", second) + " Streets"
            return first + joint + second
        if roll < 0.5:
            return f"{self.random.choice(self.names)} - {self.random.choice(self.names)}"
        if roll < 0.65:
            owner = self.random.choice(self.names).split()[0]
            return f"{owner}'s {self.random.choice(self.kinds).title()}"
        template = self.random.choice(_NAME_TEMPLATES)
        return template.format(K=self.random.choice(_NAME_KINDS),
                               N=self.random.choice(_NAME_NOUNS))

    def _name(self) -> str:
        if self.random.random() < 0.25:
            return self._composed_name()
        name = self.random.choice(self.names)
        if self.random.random() < 0.12 and not name.lower().startswith("the "):
            name = "the " + name
        return name

    def _determiner(self, phrase: str) -> str:
        determiner = self.random.choice(_DETERMINERS)
        if determiner == "a" and phrase[:1] in "aeiou":
            determiner = "an"
        return determiner

    def _kind(self) -> str:
        kind = self.random.choice(self.kinds)
        adjective = self.random.choice(_KIND_ADJECTIVES)
        phrase = f"{adjective} {kind}".strip()
        return f"{self._determiner(phrase)} {phrase}"

    def _object(self) -> str:
        noun = self.random.choice(self.objects)
        roll = self.random.random()
        if roll < 0.4:
            noun = f"{self.random.choice(_COLORS)} {noun}"
        elif roll < 0.6:
            noun = f"{self.random.choice(_SIZES)} {noun}"
        elif roll < 0.72:
            noun = f"{self.random.choice(_SIZES)} {self.random.choice(_COLORS)} {noun}"
        elif roll < 0.76:
            noun = f"{self.random.choice(_COLORS)} and {self.random.choice(_COLORS)} {noun}"
        return f"{self._determiner(noun)} {noun}"

    def _simple(self, weights: tuple[float, float, float] = (0.4, 0.35, 0.25)) -> str:
        roll = self.random.random()
        if roll < weights[0]:
            return self._name()
        if roll < weights[0] + weights[1]:
            return self._kind()
        return self._object()

    def _relation_phrase(self) -> tuple[str, str]:
        """Return (relation phrase, canonical relation or "" for an unlisted one)."""
        roll = self.random.random()
        if roll < 0.06:
            return self.random.choice(_UNLISTED_RELATIONS), ""
        if roll < 0.1:
            return self._unknown_relation_phrase(), ""
        relation = self.random.choice(self.relations)
        return self.random.choice(self.phrases_by_relation[relation]), relation

    def _unknown_relation_phrase(self) -> str:
        """Return a relation phrase of words no list holds: made-up words, then a preposition.

        Between a figure and a place, such words are still the figure's relation (for the
        recognizer to map by embedding or refuse, naming them), never the task's own words:
        read as those, "the cafe glorbed past the bank" would become two places to visit.
        """
        words = []
        for _ in range(self.random.randint(1, 2)):
            word = "".join(self.random.choice("bcdfghklmnprstvz") + self.random.choice("aeiou")
                           for _ in range(self.random.randint(2, 4)))
            words.append(word + self.random.choice(("", "", "ed", "ing", "ly", "s")))
        return " ".join([*words, self.random.choice(_UNKNOWN_RELATION_ENDS)])

    def referring_expression(self) -> list[Piece]:
        """Return one random RE as role pieces; about 45% of them are spatial."""
        if self.random.random() < 0.55:
            return [(self._simple(), "F")]
        if self.random.random() < 0.07:
            return self._figureless()
        phrase, relation = self._relation_phrase()
        pieces: list[Piece] = [(self._simple((0.15, 0.4, 0.45)), "F")]
        roll = self.random.random()
        if roll < 0.25:
            pieces.append((self.random.choice(_CLAUSES), "X"))
        if self.random.random() < 0.15 and not phrase.startswith(("right", "just", "directly")):
            pieces.append((self.random.choice(_MODIFIERS), "X"))
        pieces.append((phrase, "R"))
        if relation == "between":
            pieces += [(self._simple(), "G"), (self.random.choice(("and", "and", "&")), "X"),
                       (self._simple(), "G")]
        else:
            pieces.append((self._simple(), "G"))
        return pieces

    def _figureless(self) -> list[Piece]:
        """Return an RE without a figure: "the east of the station", "the left side of X"."""
        if self.random.random() < 0.6:
            direction = self.random.choice(("north", "south", "east", "west"))
            template = self.random.choice(_FIGURELESS_RELATIONS)
            if "ern" in template and self.random.random() < 0.5:
                direction = self.random.choice(("north", "south", "east", "west"))
            phrase = template.format(d=direction)
        else:
            phrase = self.random.choice(_FIGURELESS_SIDES)
        return [(phrase, "R"), (self._simple(), "G")]

    # -- commands ----------------------------------------------------------------------------
    def _lifted(self) -> str:
        """Return a lifted utterance, sometimes two joined with their symbols kept apart."""
        first = self.random.choice(self.utterances)
        if self.random.random() >= 0.25:
            return first
        used = _symbols_of(first)
        second = self.random.choice(self.utterances)
        needed = _symbols_of(second)
        free = [s for s in LIFTED_SYMBOLS if s not in used]
        if len(needed) > len(free):
            return first
        mapping = dict(zip(needed, free, strict=False))
        tokens = _split_words(second)
        renamed = "".join(
            mapping.get(token, token) if _is_symbol_token(tokens, i, set(needed)) else token
            for i, token in enumerate(tokens)
        )
        return first + self.random.choice(_CONJUNCTIONS) + renamed

    def example(self) -> Example:
        """Return one synthetic command with its RE spans (at most MAX_TOKENS tokens)."""
        while True:
            example = self._draw()
            if len(example.tokens) <= MAX_TOKENS:
                return example

    def _draw(self) -> Example:
        """Return one synthetic command of any length."""
        lifted = self._lifted()
        if self.random.random() < 0.35:
            lifted = re.sub(r"\b(go to|visit)\b",
                            lambda _: self.random.choice(_MOTION_VERBS), lifted)
        elif self.random.random() < _FRAMING_RATES["errand"] / 0.65:
            frames = _WATCH_FRAMES if self.random.random() < 0.2 else _ERRAND_FRAMES
            lifted = re.sub(r"\b(go to|visit)\b",
                            lambda _: self.random.choice(frames), lifted, count=1)
        if self.random.random() < _FRAMING_RATES["avoid"]:
            lifted = re.sub(r"\b(avoid|avoiding|do not go to|don't go to|never go to)\b",
                            lambda _: self.random.choice(_AVOID_FRAMES), lifted)
        roll = self.random.random()
        if roll < 0.12:
            lifted = self.random.choice(_PREFIXES) + lifted
        elif roll < 0.3:
            lifted = lifted + self.random.choice(_SUFFIXES)
        closing = ""
        if 0.3 <= roll < 0.3 + _FRAMING_RATES["closing"]:
            closing = self.random.choice(_CLOSINGS)
        lead = ""
        if self.random.random() < _FRAMING_RATES["lead"]:
            lead = self.random.choice(_CONTEXT_LEADS)
        afterthought_symbol = ""
        pieces = _split_words(lifted)
        symbols = _symbols_of(lifted)
        fills = {symbol: self.referring_expression() for symbol in symbols}
        if symbols and self.random.random() < _FRAMING_RATES["afterthought"]:
            afterthought_symbol = self.random.choice(symbols)
        # Names with relation words are told apart by their capitals: keep those as written.
        casing = self.random.random()
        tokens: list[str] = re.findall(TOKEN_PATTERN, lead)
        tags: list[str] = ["O"] * len(tokens)
        spans: list[tuple[int, int]] = []
        span_symbols: list[str] = []
        for index, piece in enumerate(pieces):
            if _is_symbol_token(pieces, index, set(symbols)):
                start = len(tokens)
                for text, role in fills[piece]:
                    words = re.findall(TOKEN_PATTERN, text)
                    if casing < 0.25 and (role != "F" and role != "G" or not _capital_trap(text)):
                        words = [w.lower() for w in words]
                    for word in words:
                        tags.append(("B-" if len(tokens) == start else "I-") + role)
                        tokens.append(word)
                spans.append((start, len(tokens)))
                span_symbols.append(piece)
                if piece == afterthought_symbol:  # once, after the symbol's first mention
                    afterthought_symbol = ""
                    words = re.findall(TOKEN_PATTERN, self.random.choice(_AFTERTHOUGHTS))
                    tokens.extend(words)
                    tags.extend("O" for _ in words)
            else:
                words = re.findall(TOKEN_PATTERN, piece)
                tokens.extend(words)
                tags.extend("O" for _ in words)
        words = re.findall(TOKEN_PATTERN, closing)
        tokens.extend(words)
        tags.extend("O" for _ in words)
        if casing > 0.9 and tokens:
            tokens[0] = tokens[0][:1].upper() + tokens[0][1:]
        return Example(tuple(tokens), tuple(spans), tuple(span_symbols), tuple(tags))

    def examples(self, count: int) -> list[Example]:
        """Return ``count`` synthetic commands."""
        return [self.example() for _ in range(count)]


_TRAP_WORDS = frozenset(
    w for phrase in (*RELATION_PHRASES, *EXTRA_RELATION_PHRASES) for w in phrase.split()
    if w not in ("the", "of", "to", "a", "from", "side", "hand"))


def _capital_trap(text: str) -> bool:
    """Return whether a name holds a relation word (then only its capitals tell it apart)."""
    return bool({w.lower() for w in text.split()} & _TRAP_WORDS) and text != text.lower()


def _split_words(text: str) -> list[str]:
    """Split text into words and the runs between them (joining them gives the text back)."""
    return [piece for piece in re.split(r"(\w+)", text) if piece]


def _is_symbol_token(pieces: Sequence[str], index: int, symbols: set[str]) -> bool:
    """Return whether ``pieces[index]`` is a lifted symbol rather than, e.g., the article a."""
    piece = pieces[index]
    if piece not in symbols:
        return False
    if piece == "a":
        following = [p for p in pieces[index + 1:] if p.strip()]
        if following and following[0] in _ARTICLE_CONTEXT:
            return False
    return True


def _symbols_of(lifted: str) -> list[str]:
    """Return the symbols used in a lifted utterance, in order of first appearance."""
    pieces = _split_words(lifted)
    found: list[str] = []
    for index, piece in enumerate(pieces):
        if _is_symbol_token(pieces, index, set(LIFTED_SYMBOLS)) and piece not in found:
            found.append(piece)
    return found


_ARTICLE_CONTEXT = frozenset({"single", "finite"})
