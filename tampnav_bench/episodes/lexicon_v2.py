"""The lexicon of ``instr-gen-v2``: words for objects, colours, rooms, materials and motions.

Plain data, kept apart from the grammar (:mod:`.instructions_v2`) so that it can be read and
extended on its own. Every entry is a phrase a person would use for the thing it names;
nothing here is made up to pad the vocabulary. Rules the grammar and its verifier rely on:

* object nouns (:data:`NOUNS`) of two categories never coincide, so a named noun points to
  one category (hypernyms such as "table" or "seat" are left out on purpose);
* colour names (:data:`COLOUR_NAMES`) of two palette colours never coincide;
* floor and wall phrases (:data:`FLOOR_PHRASES`, :data:`WALL_PHRASES`) describe what the
  material's texture and colour show; a phrase shared by several materials ("wooden floor")
  is allowed, the grammar checks that it still singles out one room.
"""

from __future__ import annotations

#: Nouns per object category (the first is the plain one). Categories not listed use their
#: name with spaces.
NOUNS: dict[str, tuple[str, ...]] = {
    "armchair": ("armchair", "easy chair", "lounge chair", "upholstered chair"),
    "bathtub": ("bathtub", "bath tub", "tub"),
    "bed": ("bed",),
    "bookshelf": ("bookshelf", "bookcase", "book shelf", "shelf of books"),
    "chair": ("chair", "dining chair", "side chair"),
    "coat_rack": ("coat rack", "coat stand", "hat stand", "coat hanger stand"),
    "coffee_table": ("coffee table", "low table", "cocktail table"),
    "desk": ("desk", "writing desk", "work desk"),
    "dining_table": ("dining table", "dinner table", "kitchen table"),
    "dresser": ("dresser", "chest of drawers", "bureau", "chest"),
    "fridge": ("fridge", "refrigerator", "icebox"),
    "kitchen_counter": ("kitchen counter", "counter", "countertop", "worktop"),
    "lamp": ("lamp", "floor lamp", "standing lamp", "lampstand"),
    "nightstand": ("nightstand", "bedside table", "night table", "bedside cabinet"),
    "office_chair": ("office chair", "desk chair", "swivel chair", "computer chair"),
    "plant": ("potted plant", "houseplant", "plant", "pot plant"),
    "rug": ("rug", "carpet runner", "mat", "area rug"),
    "shoe_rack": ("shoe rack", "shoe shelf", "shoe stand"),
    "shower": ("shower", "shower stall", "shower cubicle"),
    "sink": ("sink", "washbasin", "basin", "vanity"),
    "sofa": ("sofa", "couch", "settee"),
    "stove": ("stove", "cooker", "range", "cooktop"),
    "toilet": ("toilet", "commode", "loo", "lavatory"),
    "tv": ("TV", "television", "TV screen", "flat screen"),
    "tv_stand": ("TV stand", "media console", "entertainment unit"),
    "wardrobe": ("wardrobe", "closet cabinet", "armoire", "clothes cupboard"),
    "washing_machine": ("washing machine", "washer", "clothes washer"),
    "dryer": ("dryer", "tumble dryer", "clothes dryer"),
    "shelf": ("shelf", "shelving unit", "rack of shelves", "storage shelf"),
    "cabinet": ("cabinet", "cupboard", "storage cabinet"),
    "bench": ("bench", "wooden bench", "seat bench"),
    "mirror": ("mirror", "looking glass", "wall mirror"),
    "painting": ("painting", "picture", "artwork", "framed picture"),
    "side_table": ("side table", "end table", "accent table"),
    "laundry_basket": ("laundry basket", "laundry hamper", "hamper", "clothes basket"),
    "microwave": ("microwave", "microwave oven"),
    "oven": ("oven", "wall oven"),
    "dishwasher": ("dishwasher", "dish washer"),
    "towel_rack": ("towel rack", "towel rail", "towel bar"),
    "trash_can": ("trash can", "bin", "wastebasket", "garbage can"),
    "vase": ("vase", "flower vase"),
    "clock": ("clock", "wall clock"),
    "piano": ("piano", "upright piano", "keyboard"),
    "storage_box": ("storage box", "crate", "storage crate"),
    "window": ("window", "windowpane", "glass window"),
    "stairs": ("stairs", "staircase", "stairway", "flight of stairs"),
    "fireplace": ("fireplace", "hearth", "mantelpiece"),
    "radiator": ("radiator", "heater"),
    "ottoman": ("ottoman", "footstool", "pouf"),
    "stool": ("stool", "bar stool", "high stool"),
    "filing_cabinet": ("filing cabinet", "file cabinet"),
    "umbrella_stand": ("umbrella stand", "umbrella holder"),
    "console_table": ("console table", "hall table", "narrow table"),
    "aquarium": ("aquarium", "fish tank"),
    "globe": ("globe", "world globe"),
    "floor_cushion": ("floor cushion", "beanbag", "bean bag"),
    "crib": ("crib", "cot", "baby bed"),
    "toy_chest": ("toy chest", "toy box"),
    "ironing_board": ("ironing board",),
    "kitchen_island": ("kitchen island", "island", "breakfast bar"),
    "sideboard": ("sideboard", "buffet", "credenza"),
    "display_cabinet": ("display cabinet", "glass cabinet", "china cabinet"),
}

#: Human names of the palette colours (the first is the palette name itself).
COLOUR_NAMES: dict[str, tuple[str, ...]] = {
    "red": ("red", "bright red", "scarlet", "crimson", "cherry red"),
    "blue": ("blue", "royal blue", "cobalt", "cobalt blue", "deep blue"),
    "green": ("green", "grass green", "leaf green", "emerald", "emerald green"),
    "yellow": ("yellow", "sunflower yellow", "lemon yellow", "golden yellow"),
    "white": ("white", "snow white", "bright white", "pure white"),
    "black": ("black", "jet black", "ebony", "pitch black"),
    "grey": ("grey", "gray", "mid grey", "ash grey", "dove grey"),
    "brown": ("brown", "chocolate", "chestnut", "chocolate brown", "dark brown"),
    "orange": ("orange", "tangerine", "pumpkin orange", "bright orange"),
    "purple": ("purple", "violet", "plum", "deep purple"),
    "pink": ("pink", "rose pink", "bubblegum pink", "candy pink"),
    "beige": ("beige", "tan", "sand coloured", "oatmeal", "khaki"),
}

#: Words for each room type.
ROOM_NAMES: dict[str, tuple[str, ...]] = {
    "bedroom": ("bedroom", "bed room", "sleeping room"),
    "bathroom": ("bathroom", "restroom", "washroom"),
    "kitchen": ("kitchen", "kitchen area", "cooking area"),
    "living_room": ("living room", "lounge", "family room", "sitting room", "den",
                    "living area"),
    "dining_room": ("dining room", "dining area", "eating area", "breakfast room"),
    "office": ("office", "study", "home office", "workroom"),
    "hallway": ("hallway", "corridor", "hall", "passageway", "passage"),
    "laundry": ("laundry room", "utility room", "laundry"),
    "closet": ("closet", "walk-in closet", "storage room", "storeroom", "dressing room"),
    "entryway": ("entryway", "entrance hall", "foyer", "vestibule", "front hall", "entry"),
    "open_plan": ("open-plan area", "great room", "open living space"),
    "stairwell": ("stairwell", "landing", "stair hall"),
}

#: Size words a room may get, by the rule that makes them true (see ``room_attributes``).
ROOM_SIZE_WORDS: dict[str, tuple[str, ...]] = {
    "small": ("small", "little", "tiny", "compact", "cramped"),
    "large": ("large", "big", "spacious", "roomy", "huge", "generous"),
    "narrow": ("narrow", "slim", "thin"),
    "long": ("long", "elongated", "lengthy"),
}

#: What the floor of each material looks like.
FLOOR_PHRASES: dict[str, tuple[str, ...]] = {
    "wood_oak": ("oak floor", "wooden floor", "hardwood floor", "light wood floor", "floorboards"),
    "wood_walnut": ("walnut floor", "dark wood floor", "wooden floor", "hardwood floor"),
    "wood_ash": ("ash floor", "pale wood floor", "wooden floor", "blond wood floor"),
    "wood_cherry": ("cherry wood floor", "reddish wood floor", "wooden floor", "parquet"),
    "carpet_beige": ("beige carpet", "cream carpet", "carpeted floor", "fitted carpet"),
    "carpet_blue": ("blue carpet", "dusty blue carpet", "carpeted floor"),
    "carpet_grey": ("grey carpet", "gray carpet", "carpeted floor"),
    "carpet_rose": ("rose carpet", "pink carpet", "carpeted floor"),
    "carpet_green": ("green carpet", "moss green carpet", "carpeted floor"),
    "tile_white": ("white tiles", "white tile floor", "tiled floor"),
    "tile_blue": ("blue tiles", "pale blue tiles", "tiled floor"),
    "tile_grey": ("grey tiles", "gray tile floor", "tiled floor"),
    "tile_terracotta": ("terracotta tiles", "terracotta floor", "clay tiles", "tiled floor"),
    "checker_bw": ("checkered floor", "chequered floor", "black and white tiles",
                   "checkerboard floor"),
    "marble_white": ("white marble floor", "marble floor", "polished marble"),
    "marble_grey": ("grey marble floor", "marble floor", "veined marble"),
    "stone_slate": ("slate floor", "dark stone floor", "stone floor", "flagstones"),
    "stone_sand": ("sandstone floor", "stone floor", "sandy stone floor", "flagstones"),
}

#: What the walls of each material look like.
WALL_PHRASES: dict[str, tuple[str, ...]] = {
    "paint_white": ("white walls", "plain white walls"),
    "paint_cream": ("cream walls", "cream coloured walls", "ivory walls"),
    "paint_sage": ("sage green walls", "sage walls", "soft green walls"),
    "paint_sky": ("sky blue walls", "pale blue walls", "light blue walls"),
    "paint_blush": ("blush pink walls", "pale pink walls", "rosy walls"),
    "paint_lavender": ("lavender walls", "lilac walls", "mauve walls"),
    "paint_butter": ("butter yellow walls", "pale yellow walls", "buttery walls"),
    "paint_grey": ("grey walls", "gray walls", "light grey walls"),
    "paint_mint": ("mint green walls", "mint walls", "minty walls"),
    "paint_peach": ("peach walls", "peach coloured walls", "apricot walls"),
    "paint_taupe": ("taupe walls", "greyish brown walls", "mushroom coloured walls"),
    "tile_white_wall": ("white tiled walls", "white wall tiles"),
    "tile_aqua_wall": ("aqua tiles", "turquoise wall tiles", "aqua tiled walls"),
}

#: Motion verbs and verb phrases, by what they take.
MOVE = ("walk", "go", "head", "move", "proceed", "continue", "make your way", "carry on",
        "keep going", "travel", "stroll", "advance", "press on", "keep walking",
    "wander", "amble", "venture", "stride", "saunter", "step")
ENTER = ("enter", "go into", "walk into", "step into", "head into", "move into",
         "make your way into", "continue into", "come into", "proceed into", "pass into",
         "get into", "slip into", "wander into",
    "duck into", "pop into", "head on into", "stroll into", "turn into")
EXIT = ("exit", "leave", "walk out of", "go out of", "head out of", "step out of",
        "get out of", "move out of", "make your way out of", "come out of", "depart",
    "walk out from", "head out from", "step outside")
CROSS = ("walk through", "go through", "cross", "head through", "pass through",
         "move through", "make your way through", "walk across", "go across", "traverse",
         "continue through", "cut through",
    "stroll through", "pass across", "walk straight through", "head across")
ALONG = ("walk down", "go down", "head down", "follow", "walk along", "go along",
         "continue down", "proceed down", "move along", "travel down", "walk the length of",
         "make your way down",
    "stroll down", "head along", "walk straight down", "follow along")
PASS = ("pass", "walk past", "go past", "move past", "continue past", "head past", "walk by",
        "go by", "pass by", "stroll past", "make your way past", "keep going past",
    "skirt", "walk alongside", "walk beyond", "head beyond", "slip past")
STOP = ("stop", "wait", "halt", "stand", "pause", "come to a stop", "come to a halt", "stay",
        "remain", "finish", "end up",
    "stop walking", "come to rest", "stand still", "hold up", "stay put")
TOWARD = ("toward", "towards", "in the direction of", "over to", "up to")

#: Turn phrases; ``{d}`` is left or right.
TURN = ("turn {d}", "take a {d}", "make a {d}", "go {d}", "hang a {d}", "make a {d} turn",
        "take a {d} turn", "swing {d}", "head {d}", "turn to the {d}", "turn to your {d}",
        "veer {d}", "pivot {d}", "rotate {d}", "hook {d}")
SLIGHT = ("bear {d}", "veer slightly {d}", "keep slightly {d}", "curve {d}", "drift {d}",
          "angle {d}", "turn slightly {d}", "make a slight {d}", "take a gentle {d}")
SHARP = ("take a sharp {d}", "make a hard {d}", "turn sharply {d}", "make a sharp {d} turn",
         "do a tight {d}")
AROUND = ("turn around", "turn all the way around", "make a u-turn", "spin around",
          "about face", "turn to face the other way", "double back", "reverse direction",
          "turn back around")

#: How a side is said; ``{d}`` is left or right.
SIDE = ("on your {d}", "on the {d}", "to your {d}", "on your {d} side", "on the {d} side",
        "on your {d}-hand side", "on the {d}-hand side", "to the {d}",
    "to the {d} of you", "off to your {d}", "on the {d} of you", "at your {d}")
AHEAD = ("ahead", "in front of you", "straight ahead", "directly ahead", "ahead of you",
         "just ahead", "dead ahead",
    "directly in front of you", "right in front of you", "straight on", "up ahead")

#: Words for a doorway, plain and wide (one wider than 1.3 m).
DOOR = ("door", "doorway", "opening", "entrance", "door frame", "entry", "doorframe")
WIDE_DOOR = ("wide opening", "archway", "broad opening", "open archway", "wide doorway",
             "large opening", "double doorway")

#: Ordinals and counts for doors.
ORDINAL = ("first", "second", "third", "fourth", "fifth")
COUNT = ("one", "two", "three", "four", "five")

#: Number words for distances (metres, feet, steps).
NUMBER = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 7: "seven",
          8: "eight", 9: "nine", 10: "ten", 11: "eleven", 12: "twelve", 13: "thirteen",
          14: "fourteen", 15: "fifteen", 16: "sixteen", 17: "seventeen", 18: "eighteen",
          19: "nineteen", 20: "twenty", 25: "twenty-five", 30: "thirty", 35: "thirty-five",
          40: "forty", 45: "forty-five", 50: "fifty", 60: "sixty"}
#: Distance units: name and metres per unit (a walking step or pace ≈ 0.75 m).
UNITS = (("metres", 1.0), ("meters", 1.0), ("feet", 0.3048), ("steps", 0.75),
         ("paces", 0.75), ("yards", 0.9144))
APPROX = ("about", "roughly", "around", "approximately", "some", "maybe", "nearly")

#: Sentence openers and connectives.
NEXT = ("Now", "Next", "Then", "After that", "From there", "From here", "Afterwards",
        "At this point", "Once there", "Continuing on")
DONE = ("That is your destination.", "You have arrived.", "That is where you stop.",
        "You are done.", "This is the goal.", "You have reached the end.",
        "That's the spot.", "Your goal is right there.", "You're finished.",
        "This is where the path ends.")
SEE = ("you will see", "you'll see", "you should see", "you can see", "you will notice",
       "you'll notice", "you will pass", "you'll spot", "you will find", "look out for",
       "keep an eye out for", "there will be", "you'll come across")

#: Words for object attributes a rule can check (see ``instructions_v2.object_attributes``).
OBJECT_ATTR_WORDS: dict[str, tuple[str, ...]] = {
    "tall": ("tall", "high", "towering"),
    "short": ("short", "low", "squat"),
    "large": ("large", "big", "oversized", "huge"),
    "small": ("small", "little", "petite", "modest"),
    "wide": ("wide", "broad"),
    "narrow": ("narrow", "slender", "slim"),
    "single": ("single", "twin"),
    "double": ("double", "queen size", "wide double"),
    "long": ("long", "extended"),
}
#: Where an object stands in its room.
OBJECT_PLACE_WORDS: dict[str, tuple[str, ...]] = {
    "corner": ("in the corner", "in the corner of the room", "tucked in the corner",
               "standing in the corner"),
    "wall": ("against the wall", "along the wall", "by the wall", "up against the wall",
             "pushed against the wall"),
    "middle": ("in the middle of the room", "in the centre of the room",
               "in the center of the room", "in the middle", "at the centre of the room"),
}
#: Adverbs that may qualify a motion without changing what it claims.
MANNER = ("straight", "directly", "slowly", "carefully", "calmly", "steadily", "quickly",
          "briskly", "casually", "gently", "simply", "just")
#: Words that open an instruction as people do.
OPENERS = ("Okay, ", "Alright, ", "Ok, ", "So, ", "First, ", "To begin, ", "Please ",
           "Well, ", "Now, ", "To start, ", "Firstly, ", "Initially, ", "Okay so, ",
           "Alright then, ", "From the start, ")

#: Names of house-gen-v2's added palette colours.
COLOUR_NAMES.update({
    "navy": ("navy", "navy blue", "dark blue", "midnight blue"),
    "teal": ("teal", "dark teal", "blue-green", "petrol blue"),
    "maroon": ("maroon", "burgundy", "wine red", "oxblood"),
    "olive": ("olive", "olive green", "khaki green", "moss green"),
    "turquoise": ("turquoise", "aqua", "cyan", "bright turquoise"),
    "coral": ("coral", "salmon", "salmon pink", "coral pink"),
    "cream": ("cream", "ivory", "off-white", "eggshell"),
    "charcoal": ("charcoal", "charcoal grey", "dark grey", "graphite"),
    "lavender": ("lavender", "lilac", "pale purple", "mauve"),
    "mint": ("mint", "mint green", "pale green", "pistachio"),
    "mustard": ("mustard", "mustard yellow", "ochre", "dark yellow"),
})
COLOUR_NAMES["yellow"] = ("yellow", "sunflower yellow", "lemon yellow", "golden yellow",
                          "canary yellow")

#: Shape variants of house-gen-v2 furniture: ``{c}`` is the colour and a space (or nothing),
#: ``{n}`` the noun.
VARIANT_NAMES: dict[tuple[str, str], tuple[str, ...]] = {
    ("bed", "platform"): ("{c}platform bed", "low {c}bed", "{c}bed on a low platform"),
    ("bed", "panel"): ("{c}panel bed", "{c}bed with a footboard", "{c}bed with a tall headboard"),
    ("bed", "four_poster"): ("{c}four-poster bed", "{c}canopy bed", "{c}bed with four posts"),
    ("chair", "ladder_back"): ("{c}ladder-back chair", "{c}{n} with a ladder back"),
    ("chair", "slat_back"): ("{c}slatted chair", "{c}spindle-back chair", "{c}{n} with slats"),
    ("chair", "solid_back"): ("{c}{n} with a solid back", "{c}high-backed chair"),
    ("sofa", "track_arm"): ("{c}{n} with square arms", "{c}boxy {n}"),
    ("sofa", "rolled_arm"): ("{c}{n} with rolled arms", "{c}chesterfield", "{c}curved-arm {n}"),
    ("sofa", "armless"): ("armless {c}{n}", "{c}{n} without arms", "{c}backless-armed {n}"),
    ("armchair", "club"): ("{c}club chair", "{c}chunky armchair"),
    ("armchair", "wingback"): ("{c}wingback chair", "{c}wing chair", "{c}high wingback"),
    ("armchair", "slipper"): ("{c}slipper chair", "armless {c}{n}"),
    ("dining_table", "round"): ("round {c}{n}", "{c}pedestal table", "circular {c}{n}"),
    ("dining_table", "trestle"): ("{c}trestle table", "{c}farmhouse table"),
    ("dining_table", "four_leg"): ("four-legged {c}{n}", "rectangular {c}{n}"),
    ("coffee_table", "round"): ("round {c}{n}", "circular {c}{n}"),
    ("coffee_table", "trestle"): ("{c}{n} on trestles",),
    ("coffee_table", "four_leg"): ("rectangular {c}{n}", "oblong {c}{n}"),
    ("side_table", "round"): ("round {c}{n}", "little round {c}{n}"),
    ("side_table", "four_leg"): ("square {c}{n}",),
    ("lamp", "drum_shade"): ("{c}{n} with a drum shade", "{c}shaded {n}"),
    ("lamp", "arc"): ("{c}arc lamp", "{c}arching {n}", "{c}curved {n}"),
    ("lamp", "tripod"): ("{c}tripod lamp", "{c}{n} on three legs"),
    ("desk", "pedestal"): ("{c}{n} with drawers", "{c}pedestal desk"),
    ("desk", "open_legs"): ("{c}{n} on four legs", "{c}open desk"),
    ("bookshelf", "with_doors"): ("{c}{n} with cupboard doors", "{c}glass-door bookcase"),
    ("bookshelf", "ladder"): ("{c}ladder shelf", "{c}stepped {n}"),
    ("ottoman", "round"): ("round {c}{n}", "{c}drum ottoman"),
    ("ottoman", "square"): ("square {c}{n}", "{c}cube ottoman"),
}
#: Names of the house-gen-v2 frame materials.
FRAME_NAMES: dict[str, tuple[str, ...]] = {
    "oak": ("oak", "light oak", "oak wood"),
    "walnut": ("walnut", "dark walnut", "dark wooden"),
    "pine": ("pine", "pale pine", "light wooden"),
    "black_metal": ("black metal", "wrought iron", "black iron"),
    "steel": ("steel", "chrome", "stainless steel", "silver metal"),
    "brass": ("brass", "polished brass", "gold coloured"),
    "white_painted": ("white painted", "painted white", "whitewashed"),
}
#: What the frame material is said of, per category ("legs", "frame", "handles", "base").
FRAME_PART: dict[str, str] = {
    "chair": "legs", "dining_table": "legs", "coffee_table": "legs", "side_table": "legs",
    "desk": "legs", "sofa": "legs", "armchair": "legs", "stool": "legs", "console_table": "legs",
    "tv_stand": "legs", "bed": "frame", "lamp": "stand", "cabinet": "handles",
    "sideboard": "handles", "filing_cabinet": "handles",
}

NOUNS.update({
    "exercise_bike": ("exercise bike", "stationary bike", "spin bike"),
    "treadmill": ("treadmill", "running machine"),
    "pool_table": ("pool table", "billiard table", "snooker table"),
    "ping_pong_table": ("ping pong table", "table tennis table"),
    "guitar": ("guitar", "acoustic guitar", "guitar on its stand"),
    "drum_kit": ("drum kit", "drum set", "set of drums"),
    "grandfather_clock": ("grandfather clock", "longcase clock", "pendulum clock"),
    "bar_cart": ("bar cart", "drinks trolley", "serving cart"),
    "wine_rack": ("wine rack", "bottle rack"),
    "easel": ("easel", "painting easel", "artist's easel"),
    "standing_fan": ("standing fan", "floor fan", "electric fan", "pedestal fan"),
    "water_cooler": ("water cooler", "water dispenser"),
    "speaker": ("speaker", "loudspeaker", "floor speaker"),
    "air_purifier": ("air purifier", "air filter"),
    "vacuum_cleaner": ("vacuum cleaner", "vacuum", "hoover"),
    "printer": ("printer", "printer stand"),
    "bird_cage": ("bird cage", "birdcage", "parrot cage"),
    "dog_bed": ("dog bed", "pet bed", "dog basket"),
    "cat_tree": ("cat tree", "scratching post", "cat tower"),
    "recliner": ("recliner", "reclining chair", "recliner chair"),
    "chaise_longue": ("chaise longue", "daybed", "chaise lounge"),
    "rocking_chair": ("rocking chair", "rocker"),
    "suitcase": ("suitcase", "piece of luggage", "travel case"),
    "step_ladder": ("stepladder", "step ladder", "folding ladder"),
    "drying_rack": ("drying rack", "clothes airer", "clothes horse"),
    "magazine_rack": ("magazine rack", "newspaper rack"),
    "log_basket": ("log basket", "firewood basket", "basket of logs"),
    "plant_stand": ("plant stand", "flower stand"),
    "rocking_horse": ("rocking horse", "toy horse"),
    "dollhouse": ("dollhouse", "doll's house", "toy house"),
    "punching_bag": ("punching bag", "boxing bag", "heavy bag"),
    "record_player": ("record player", "turntable", "gramophone"),
    "statue": ("statue", "sculpture", "stone bust"),
})
VARIANT_NAMES.update({
    ("painting", "sky"): ("{c}painting of a blue sky", "{c}cloudscape", "{c}sky painting"),
    ("painting", "sea"): ("{c}seascape", "{c}painting of the sea", "{c}ocean painting"),
    ("painting", "meadow"): ("{c}landscape painting", "{c}painting of a green meadow",
                             "{c}countryside painting"),
    ("painting", "sunset"): ("{c}sunset painting", "{c}painting of a sunset"),
    ("painting", "desert"): ("{c}desert painting", "{c}painting of sand dunes"),
    ("painting", "night"): ("{c}night scene", "{c}painting of the night sky",
                            "{c}dark painting"),
    ("window", "two_pane"): ("{c}double window", "{c}{n} with two panes", "{c}casement window"),
    ("window", "four_pane"): ("{c}four-pane window", "{c}{n} with a cross frame",
                              "{c}divided window"),
    ("window", "single_pane"): ("{c}picture window", "{c}single-pane window", "{c}large window"),
})

#: Names for rooms by a role their contents or place give them (see ``room_roles``).
ROOM_ROLE_NAMES: dict[str, tuple[str, ...]] = {
    "master": ("master bedroom", "main bedroom", "primary bedroom", "biggest bedroom"),
    "nursery": ("nursery", "baby's room", "baby room"),
    "kids": ("kids' room", "children's room", "child's bedroom", "playroom"),
    "ensuite": ("en-suite", "en-suite bathroom", "ensuite", "attached bathroom"),
    "powder": ("powder room", "half bath", "guest toilet", "cloakroom"),
    "library": ("library", "reading room", "book room"),
    "eat_in": ("eat-in kitchen", "kitchen-diner", "kitchen with the dining table"),
    "mudroom": ("mudroom", "boot room"),
    "stair_hall": ("stair hall", "hall with the staircase", "stairwell"),
    "gym": ("home gym", "workout room", "exercise room"),
    "music": ("music room", "music corner"),
    "games": ("games room", "game room", "billiard room"),
}

#: Door words that claim a width: narrow (≤ 0.85 m), wide (≥ 1.1 m; "archway"-like ones
#: are in WIDE_DOOR, ≥ 1.3 m).
NARROW_DOOR = ("narrow doorway", "narrow door", "small doorway", "slim doorway")
BROAD_DOOR = ("wide doorway", "broad doorway", "generous doorway")
#: Ways of naming where the walk ends.
GOAL = ("destination", "goal", "end point", "endpoint", "final spot", "stopping point",
        "target", "finishing point")

# More shade names people use for the palette colours (each stays with one colour).
for _c, _more in {
    "red": ("ruby", "tomato red", "fire engine red", "poppy red"),
    "blue": ("sapphire", "azure", "bright blue", "cornflower blue"),
    "green": ("bottle green", "jade", "kelly green", "apple green"),
    "yellow": ("butter yellow", "primrose", "sunny yellow"),
    "white": ("chalk white", "milky white", "frost white"),
    "black": ("coal black", "inky black", "matte black", "onyx"),
    "grey": ("stone grey", "pewter", "smoke grey", "silvery grey"),
    "brown": ("coffee brown", "cocoa", "mahogany", "umber"),
    "orange": ("amber", "burnt orange", "apricot orange", "marigold"),
    "purple": ("aubergine", "grape", "amethyst", "royal purple"),
    "pink": ("blush pink", "fuchsia", "hot pink", "flamingo pink"),
    "beige": ("biscuit", "camel", "fawn", "taupe beige"),
    "navy": ("indigo", "ink blue", "deep navy"),
    "teal": ("peacock blue", "deep teal", "sea blue"),
    "maroon": ("claret", "plum red", "dark red"),
    "olive": ("army green", "sage olive", "dark olive"),
    "turquoise": ("sky turquoise", "lagoon blue", "pool blue"),
    "coral": ("peach pink", "melon", "bright coral"),
    "cream": ("vanilla", "buttermilk", "natural white"),
    "charcoal": ("soot grey", "gunmetal", "anthracite"),
    "lavender": ("wisteria", "heather", "orchid"),
    "mint": ("seafoam", "spearmint", "celadon"),
    "mustard": ("saffron", "honey yellow", "curry yellow"),
}.items():
    COLOUR_NAMES[_c] = (*COLOUR_NAMES[_c], *_more)

# More nouns people use for the common categories.
for _k, _more in {
    "bed": ("bedstead",),
    "sofa": ("lounge sofa",),
    "armchair": ("reading chair", "arm chair"),
    "chair": ("straight chair",),
    "coffee_table": ("centre table", "living room table"),
    "dining_table": ("dining room table", "eating table"),
    "fridge": ("fridge freezer", "refrigerator freezer"),
    "tv": ("television set", "flatscreen TV"),
    "wardrobe": ("cupboard for clothes", "tall cupboard"),
    "plant": ("indoor plant", "leafy plant"),
    "kitchen_counter": ("kitchen unit", "work surface"),
    "toilet": ("water closet",),
    "rug": ("floor rug", "runner"),
    "lamp": ("reading lamp", "light"),
    "shelf": ("shelves", "open shelving"),
    "washing_machine": ("washing machine unit", "laundry machine"),
}.items():
    NOUNS[_k] = (*NOUNS[_k], *_more)

#: Features every object of a category has (its builder always makes them), as suffixes.
FEATURES: dict[str, tuple[str, ...]] = {
    "bed": ("with white pillows", "with its pillows", "with a headboard", "with the bedspread"),
    "sofa": ("with cushions", "with its seat cushions", "with throw cushions"),
    "armchair": ("with a cushion", "with a padded seat"),
    "wardrobe": ("with two doors", "with double doors", "with metal handles"),
    "dresser": ("with drawers", "with knobs on the drawers", "with three drawers"),
    "nightstand": ("with two drawers", "with a drawer"),
    "sink": ("with a mirror above it", "with a tap", "with a faucet", "with the mirror over it"),
    "toilet": ("with the lid", "with a cistern", "with a flush tank"),
    "bathtub": ("with a tap", "with a faucet", "full of water"),
    "fridge": ("with a freezer compartment", "with two handles", "with the freezer on top"),
    "stove": ("with burners", "with four burners", "with a hob on top", "with an oven door"),
    "plant": ("with green leaves", "with leaves", "in a pot"),
    "tv": ("with a black screen", "on a low cabinet", "with a dark screen"),
    "fireplace": ("with a mantel", "with a mantelpiece", "with glowing embers"),
    "piano": ("with white keys", "with its keyboard"),
    "aquarium": ("with a goldfish", "full of water", "with a fish inside"),
    "grandfather_clock": ("with a glass front", "with a white dial"),
    "shower": ("with a glass screen", "with a shower head", "with a glass door"),
    "clock": ("with hands", "with a white face", "with a white dial"),
    "display_cabinet": ("with glass doors", "with china inside", "with plates on display"),
    "kitchen_island": ("with a countertop", "with an overhanging top"),
    "bookshelf": ("with books", "full of books", "lined with books"),
    "easel": ("with a canvas", "holding a canvas"),
    "bird_cage": ("with bars", "on a stand"),
    "guitar": ("on a stand", "standing upright"),
    "wine_rack": ("with bottles", "full of bottles", "with wine bottles"),
    "bar_cart": ("with bottles on top", "with two shelves"),
    "plant_stand": ("with a plant on top", "holding a plant"),
    "treadmill": ("with a console", "with a running belt"),
    "record_player": ("with a turntable on top", "with a record on it"),
    "suitcase": ("with a handle", "on wheels"),
    "statue": ("on a plinth", "on a pedestal", "on a stone base"),
}

#: Ways of putting an instruction step, said before an imperative.
LEADS = ("you'll want to ", "you need to ", "you should ", "go ahead and ", "make sure to ",
         "try to ", "be sure to ", "you will need to ", "just ", "simply ")


# --------------------------------------------------------------------------- revision 2
# instr-gen-v2 revision 2 (2026-12-15): more of the words people use for the same motions,
# places and things. Every addition keeps the rules above (one category per noun, one palette
# colour per colour name, no claim a rule cannot check); measured on r2r-proc-v2 val_unseen,
# revision 1 used 822 distinct words, the target is 1,000.

def _more(table: tuple[str, ...], *extra: str) -> tuple[str, ...]:
    """``table`` followed by the ``extra`` entries it does not have yet (order kept)."""
    return (*table, *(e for e in extra if e not in table))


MOVE = _more(MOVE, "march", "trek", "pace", "tread", "roam", "mosey", "trot", "shuffle",
             "hurry", "scoot", "journey", "progress", "push on", "keep moving", "go on",
             "move ahead", "move forward", "go forward", "walk forward", "head forward",
             "walk ahead", "go ahead", "keep heading", "walk on", "hike")
ENTER = _more(ENTER, "go inside", "step inside", "walk inside", "head inside", "enter into",
              "walk right into", "go right into", "make your way inside", "proceed inside",
              "cross into", "move on into", "carry on into", "continue on into",
              "walk on into", "arrive in", "wander on into", "stride into", "venture into",
              "amble into", "march into", "step right into", "go on into")
EXIT = _more(EXIT, "emerge from", "exit out of", "proceed out of", "continue out of",
             "slip out of", "duck out of", "walk away from", "vacate", "make an exit from",
             "stroll out of", "wander out of", "stride out of", "pass out of",
             "march out of", "get yourself out of")
CROSS = _more(CROSS, "walk straight across", "pass straight through", "proceed through",
              "proceed across", "travel through", "travel across", "wander through",
              "amble through", "stride through", "stride across", "make your way across",
              "journey through", "keep going through", "carry on through", "walk right through",
              "go right through", "go straight through", "move across", "trek through",
              "hurry through", "navigate through", "march through", "hike across")
ALONG = _more(ALONG, "proceed along", "continue along", "stroll along", "travel along",
              "wander down", "amble down", "stride down", "go straight down",
              "make your way along", "carry on down", "keep walking down", "keep going down",
              "move down", "trek down", "follow the length of", "go the length of",
              "navigate down", "march down", "hurry down", "walk all the way down",
              "go all the way down")
PASS = _more(PASS, "stroll by", "amble past", "wander past", "stride past", "proceed past",
             "travel past", "move by", "head by", "keep walking past", "carry on past",
             "step past", "brush past", "edge past", "squeeze past", "sweep past",
             "cruise past", "breeze past", "march past", "hurry past", "walk on past",
             "go on past")
STOP = _more(STOP, "come to a standstill", "rest", "settle", "park yourself", "plant yourself",
             "freeze", "stop and wait", "stop moving", "cease walking",
             "take your place", "position yourself", "station yourself", "wait patiently",
             "linger")
TOWARD = _more(TOWARD, "straight toward", "straight towards", "directly toward",
               "over towards", "across to", "on toward", "on towards", "ahead toward",
               "right up to", "all the way to", "as far as")
TURN = _more(TURN, "swivel {d}", "spin {d}", "twist {d}", "swing to the {d}", "veer to the {d}",
             "cut {d}", "go to your {d}", "head to your {d}", "turn towards the {d}",
             "turn towards your {d}", "steer {d}", "wheel {d}", "curl {d}", "turn off {d}",
             "bank {d}", "branch off {d}", "make your way {d}", "go off to the {d}")
SLIGHT = _more(SLIGHT, "bend {d}", "edge {d}", "lean {d}", "fork {d}", "keep to the {d}",
               "stay {d}", "go slightly {d}", "head slightly {d}", "tilt {d}", "ease {d}",
               "slant {d}", "nudge {d}", "go a little {d}", "turn a bit {d}",
               "turn a little to the {d}", "swerve {d}", "move slightly {d}",
               "angle slightly to the {d}")
SHARP = _more(SHARP, "turn hard {d}", "whip {d}", "swing hard {d}", "cut sharply {d}",
              "take a steep {d}", "make an abrupt {d}", "turn abruptly {d}",
              "take a tight {d} turn", "take a hairpin {d}", "swing sharply {d}",
              "make a tight {d}")
AROUND = _more(AROUND, "turn round", "about-turn", "swing around", "turn yourself around",
               "flip around", "spin round", "pivot around", "rotate around", "wheel around",
               "face the opposite way", "face the opposite direction", "turn back",
               "swivel around", "do an about-turn")
SIDE = _more(SIDE, "on your {d} hand", "at the {d}", "off to the {d}", "over on your {d}",
             "over to your {d}", "along your {d}", "along the {d} side", "to the {d} side",
             "on the {d} side of you", "to your {d}-hand side", "over on the {d}",
             "just to your {d}", "on your immediate {d}")
AHEAD = _more(AHEAD, "in front", "straight in front of you", "just in front of you",
              "right ahead", "further ahead", "directly before you", "before you",
              "right before you", "a little ahead",
              "facing you", "in your path")
DOOR = _more(DOOR, "door opening", "gap", "threshold", "portal", "way through", "open door",
             "passage door", "exit", "doorwell")
WIDE_DOOR = _more(WIDE_DOOR, "arch", "wide arch", "big opening", "generous opening",
                  "open passage", "wide gap", "open arch", "wide entrance", "broad archway",
                  "large archway", "grand opening", "huge opening")
NARROW_DOOR = _more(NARROW_DOOR, "tight doorway", "skinny doorway", "slender doorway",
                    "narrow opening", "small door", "little doorway", "thin doorway")
BROAD_DOOR = _more(BROAD_DOOR, "roomy doorway", "large doorway", "big doorway", "broad door",
                   "wide door", "generous opening", "spacious doorway")
MANNER = _more(MANNER, "forward", "onward", "leisurely", "purposefully", "quietly",
               "cautiously", "swiftly", "promptly", "smoothly", "confidently", "unhurriedly",
               "steadily forward")
APPROX = _more(APPROX, "close to", "almost", "just about", "more or less", "somewhere around",
               "something like")
NEXT = _more(NEXT, "Subsequently", "Thereafter", "Following that", "Shortly after",
             "Moments later", "Further on", "A bit later", "Eventually", "Soon",
             "Beyond that", "After this", "Having done that", "With that done", "Now then")
DONE = _more(DONE, "You have reached your destination.", "You've made it.",
             "Your journey ends here.", "That completes the route.", "This marks the end.",
             "Job done.", "The walk is over.", "Nothing more to do.", "That's it.",
             "That is all.", "You can rest now.", "Mission accomplished.",
             "Well done, you are there.", "That is the end of the route.")
SEE = _more(SEE, "you're going to see", "you will observe", "you'll encounter",
            "watch for", "you will come upon", "you'll pass by", "keep your eyes peeled for",
            "be on the lookout for", "you will spot", "you will walk past", "there is",
            "you'll catch sight of", "you should notice", "you might notice")
GOAL = _more(GOAL, "finish line", "resting place", "final position", "arrival point",
             "journey's end", "final destination", "stopping place", "last stop")
OPENERS = _more(OPENERS, "Hi, ", "Hello, ", "Right, ", "Good, ", "OK, ", "Alright now, ",
                "Okay then, ", "Hey, ", "To get there, ", "Starting off, ", "Right then, ",
                "Here we go: ", "Let's see, ")
LEADS = _more(LEADS, "I want you to ", "I'd like you to ", "you're going to ",
              "you are going to ", "your task is to ", "please ", "kindly ", "now ",
              "you must ", "you have to ", "the next step is to ", "it's time to ",
              "remember to ", "don't forget to ")

for _t, _more_words in {
    "bedroom": ("bedchamber", "sleeping quarters", "sleeping area"),
    "bathroom": ("toilet room", "wash room", "WC"),
    "kitchen": ("kitchenette", "galley", "kitchen space"),
    "living_room": ("front room", "lounge room", "TV room", "parlour", "parlor",
                    "sitting area", "lounge area", "living space", "day room"),
    "dining_room": ("dining space", "dinette", "dining nook"),
    "office": ("workspace", "work room", "office room", "computer room", "studio"),
    "hallway": ("walkway", "connecting hallway", "hall corridor"),
    "laundry": ("laundry area", "utility area", "washing room", "laundry space"),
    "closet": ("store room", "box room", "wardrobe room", "storage space", "storage closet"),
    "entryway": ("entry hall", "reception hall", "entrance area", "front entrance", "lobby"),
    "open_plan": ("open space", "open living area", "open plan room", "combined living space"),
    "stairwell": ("staircase hall", "stair landing", "stairway hall"),
}.items():
    ROOM_NAMES[_t] = _more(ROOM_NAMES[_t], *_more_words)

for _r, _more_words in {
    "master": ("largest bedroom", "master suite", "principal bedroom"),
    "nursery": ("baby nursery", "infant's room"),
    "kids": ("kids room", "kid's room", "children's bedroom", "child's room"),
    "ensuite": ("attached bath", "private bathroom", "en suite"),
    "powder": ("guest bathroom", "guest loo", "guest WC"),
    "library": ("book-lined room", "room full of books"),
    "eat_in": ("kitchen dining area", "dine-in kitchen", "family kitchen"),
    "mudroom": ("boot-room", "coat room"),
    "stair_hall": ("staircase hall", "hallway with the stairs", "hall with the stairs"),
    "gym": ("fitness room", "gym", "exercise space", "training room"),
    "music": ("music studio",),
    "games": ("rec room", "recreation room", "games area"),
}.items():
    ROOM_ROLE_NAMES[_r] = _more(ROOM_ROLE_NAMES[_r], *_more_words)

for _s, _more_words in {
    "small": ("modest", "cosy", "cozy", "snug", "petite", "poky"),
    "large": ("vast", "sizeable", "ample", "expansive", "grand", "massive"),
    "narrow": ("skinny", "tight"),
    "long": ("extended", "stretched-out"),
}.items():
    ROOM_SIZE_WORDS[_s] = _more(ROOM_SIZE_WORDS[_s], *_more_words)

for _a, _more_words in {
    "tall": ("lofty", "tall-standing"),
    "short": ("low-slung", "stubby", "stumpy"),
    "large": ("massive", "hefty", "sizeable", "bulky", "chunky"),
    "small": ("tiny", "compact", "mini", "diminutive", "dinky"),
    "wide": ("extra-wide", "wide-set"),
    "narrow": ("thin", "skinny"),
    "long": ("lengthy", "elongated"),
}.items():
    OBJECT_ATTR_WORDS[_a] = _more(OBJECT_ATTR_WORDS[_a], *_more_words)

for _p, _more_words in {
    "corner": ("in a corner", "set in the corner", "placed in the corner",
               "sitting in the corner", "wedged into the corner"),
    "wall": ("flush against the wall", "lined up against the wall", "set against the wall",
             "placed along the wall", "backed against the wall", "next to the wall"),
    "middle": ("in the centre", "in the center", "at the center of the room",
               "in the heart of the room", "right in the middle of the room",
               "standing in the middle of the room", "placed centrally"),
}.items():
    OBJECT_PLACE_WORDS[_p] = _more(OBJECT_PLACE_WORDS[_p], *_more_words)

for _k, _more_words in {
    "sofa": ("divan",),
    "coffee_table": ("tea table", "lounge table"),
    "desk": ("study desk", "computer desk", "workstation"),
    "dresser": ("drawer unit", "set of drawers", "tallboy"),
    "fridge": ("fridge-freezer",),
    "kitchen_counter": ("benchtop", "counter top", "kitchen bench"),
    "lamp": ("floor light", "standard lamp", "uplighter"),
    "nightstand": ("bedside stand", "night stand", "bedside locker"),
    "office_chair": ("task chair", "rolling chair", "revolving chair"),
    "plant": ("potted shrub", "greenery", "pot of greenery"),
    "rug": ("throw rug", "runner rug"),
    "shoe_rack": ("shoe organiser", "rack for shoes", "shoe storage"),
    "shower": ("shower cabin", "shower enclosure", "walk-in shower", "shower booth"),
    "sink": ("wash basin", "hand basin", "wash hand basin"),
    "stove": ("hob", "kitchen range", "range cooker", "stovetop"),
    "toilet": ("toilet bowl", "toilet seat"),
    "tv": ("telly", "TV set"),
    "tv_stand": ("TV unit", "TV cabinet", "TV console", "media unit", "television stand"),
    "wardrobe": ("wardrobe cabinet", "clothes wardrobe"),
    "washing_machine": ("front loader", "laundry washer"),
    "dryer": ("drying machine", "clothes drier"),
    "shelf": ("set of shelves", "shelf unit"),
    "cabinet": ("storage cupboard", "cabinet unit"),
    "painting": ("art piece", "piece of art", "framed painting", "framed artwork", "wall art",
                 "art print"),
    "side_table": ("occasional table", "lamp table"),
    "laundry_basket": ("washing basket", "laundry bin", "linen basket"),
    "oven": ("built-in oven", "oven unit"),
    "dishwasher": ("dishwashing machine",),
    "towel_rack": ("towel holder", "towel stand"),
    "trash_can": ("rubbish bin", "trash bin", "waste bin", "dustbin", "garbage bin",
                  "litter bin"),
    "vase": ("urn", "decorative vase"),
    "clock": ("timepiece",),
    "piano": ("pianoforte", "piano keyboard"),
    "storage_box": ("storage bin", "storage container"),
    "window": ("pane of glass", "glazed window"),
    "stairs": ("steps", "set of stairs", "flight of steps"),
    "fireplace": ("chimney breast", "fire surround"),
    "radiator": ("heating radiator", "wall heater"),
    "ottoman": ("foot stool", "footrest", "hassock"),
    "stool": ("counter stool", "perch stool"),
    "filing_cabinet": ("file drawers", "filing drawers"),
    "umbrella_stand": ("umbrella rack", "umbrella bucket"),
    "console_table": ("entry table", "entryway table", "sofa table"),
    "aquarium": ("fishtank",),
    "globe": ("terrestrial globe", "globe of the world", "spinning globe"),
    "floor_cushion": ("sitting cushion", "floor pillow"),
    "crib": ("baby cot", "cradle", "infant bed"),
    "toy_chest": ("toy trunk", "toy storage", "box of toys"),
    "ironing_board": ("ironing table", "iron board"),
    "kitchen_island": ("island counter", "center island", "centre island", "island unit"),
    "sideboard": ("buffet cabinet",),
    "display_cabinet": ("curio cabinet", "vitrine", "showcase", "glass-fronted cabinet"),
    "exercise_bike": ("exercise bicycle", "cycling machine", "fitness bike"),
    "treadmill": ("walking machine", "jogging machine"),
    "pool_table": ("billiards table",),
    "ping_pong_table": ("ping-pong table",),
    "drum_kit": ("drums",),
    "grandfather_clock": ("floor clock",),
    "bar_cart": ("drinks cart", "bar trolley", "tea trolley"),
    "wine_rack": ("wine shelf", "wine holder", "rack of wine"),
    "easel": ("art easel", "drawing easel"),
    "standing_fan": ("fan", "floor-standing fan"),
    "water_cooler": ("drinking water dispenser",),
    "speaker": ("tower speaker", "stereo speaker"),
    "air_purifier": ("air cleaner", "purifier"),
    "vacuum_cleaner": ("upright vacuum",),
    "printer": ("office printer",),
    "bird_cage": ("budgie cage", "bird's cage"),
    "dog_bed": ("dog cushion", "pet cushion"),
    "cat_tree": ("cat climber", "cat scratching post"),
    "recliner": ("reclining armchair",),
    "chaise_longue": ("chaise", "lounger", "fainting couch"),
    "rocking_chair": ("rocking seat",),
    "suitcase": ("luggage", "travel bag"),
    "step_ladder": ("ladder",),
    "drying_rack": ("airer", "laundry rack"),
    "magazine_rack": ("magazine holder", "magazine stand"),
    "log_basket": ("wood basket", "log holder"),
    "plant_stand": ("flower pedestal",),
    "dollhouse": ("doll house", "miniature house"),
    "punching_bag": ("punchbag",),
    "record_player": ("vinyl player", "record deck", "phonograph"),
    "statue": ("bust", "marble bust"),
}.items():
    NOUNS[_k] = _more(NOUNS[_k], *_more_words)

#: Where the walk ends beside a landmark, and in front of one that is ahead.
NEAR = ("next to", "beside", "by", "near", "close to", "alongside", "right next to", "just by",
        "right beside", "just next to", "immediately beside", "within reach of", "adjacent to",
        "up close to", "near to", "just beside")
IN_FRONT = ("in front of", "facing", "right in front of", "just before", "directly in front of",
            "just in front of", "straight in front of", "opposite")
#: Turns stated by size (see ``instructions_v2.DEGREE_CLAIMS``); ``{d}`` left or right, ``{c}``
#: the matching rotation word.
SPIN = {"left": ("anticlockwise", "counterclockwise", "counter-clockwise"),
        "right": ("clockwise",)}
DEGREES: dict[int, tuple[str, ...]] = {
    90: ("turn ninety degrees to the {d}", "make a ninety-degree {d} turn",
         "turn {d} at a right angle", "make a quarter turn to the {d}",
         "turn {d} by ninety degrees", "do a quarter turn {d}", "rotate ninety degrees {c}",
         "make a right-angle turn to the {d}", "turn a quarter {c}"),
    45: ("turn forty-five degrees to the {d}", "make a forty-five degree turn {d}",
         "turn {d} by about forty-five degrees", "rotate forty-five degrees {c}",
         "angle forty-five degrees to the {d}"),
}
DEGREES_180 = ("turn a hundred and eighty degrees", "do a one-eighty", "make a half turn",
               "turn through a hundred and eighty degrees", "turn in a half circle")

for _c, _more_words in {
    "red": ("brick red", "rust red", "garnet", "vermilion"),
    "blue": ("ultramarine", "denim blue", "electric blue"),
    "green": ("forest green", "lime green", "shamrock green"),
    "yellow": ("daffodil yellow", "banana yellow", "straw yellow"),
    "white": ("alabaster", "paper white", "cotton white"),
    "black": ("raven black", "midnight black", "carbon black"),
    "grey": ("cloud grey", "fog grey", "concrete grey"),
    "brown": ("walnut brown", "toffee", "caramel", "hazel"),
    "orange": ("copper", "rust orange", "carrot orange", "papaya"),
    "purple": ("mulberry", "magenta", "damson"),
    "pink": ("raspberry pink", "shell pink", "peony pink"),
    "beige": ("sand", "stone beige", "linen"),
    "navy": ("marine blue", "admiral blue", "dusk blue"),
    "teal": ("dark cyan", "spruce"),
    "maroon": ("merlot", "cranberry", "beetroot"),
    "olive": ("avocado", "fern green", "lichen green"),
    "turquoise": ("caribbean blue", "robin's egg blue", "aquamarine"),
    "coral": ("living coral", "watermelon", "grapefruit pink"),
    "cream": ("champagne", "magnolia", "porcelain"),
    "charcoal": ("iron grey", "lead grey", "storm grey"),
    "lavender": ("periwinkle", "pale violet", "thistle"),
    "mint": ("sea green", "pale jade", "duck-egg green"),
    "mustard": ("turmeric", "goldenrod", "dijon"),
}.items():
    COLOUR_NAMES[_c] = _more(COLOUR_NAMES[_c], *_more_words)

for _t, _more_words in {
    "living_room": ("drawing room", "salon"),
    "bathroom": ("bathing room",),
    "dining_room": ("dining hall",),
    "office": ("study room",),
    "closet": ("cubby", "storage nook"),
    "entryway": ("front lobby", "entrance lobby"),
}.items():
    ROOM_NAMES[_t] = _more(ROOM_NAMES[_t], *_more_words)
