from humanise.model.mentions import named_labels, nothing_named

ROOM = ["sofa", "stool", "bookshelf", "coffee table", "armchair"]


def test_labels_synonyms_and_plurals_are_names():
    assert named_labels("sit on the sofa", ROOM) == ["sofa"]
    assert named_labels("take a seat on the couch", ROOM) == ["sofa"]
    assert named_labels("go over to the bookcase", ROOM) == ["bookshelf"]
    assert named_labels("walk between the stools", ROOM) == ["stool"]
    assert named_labels("sit on the stool closest to the bookshelf", ROOM) == [
        "bookshelf", "stool"]


def test_a_word_inside_another_word_is_no_name():
    assert named_labels("walk to the sofabed", ROOM) == []  # not the whole word
    assert named_labels("sit on the chair", ["armchair"]) == ["armchair"]  # synonym
    assert named_labels("sit on the chair", ["armchair", "chair"]) == ["chair"]


def test_a_sentence_that_names_nothing_is_refused_in_one_line_listing_the_objects():
    for text in ("fly to the moon", "sit on the piano"):
        complaint = nothing_named(text, ROOM, "living_room")
        assert complaint is not None and "\n" not in complaint
        assert "living_room" in complaint and "armchair, bookshelf" in complaint
    assert nothing_named("lie down on the settee", ROOM, "x") is None
