from humanise.scene.synonyms import SYNONYMS, names_in_scene, synonyms


def test_a_broad_synonym_is_kept_only_where_it_names_nothing_else():
    alone = names_in_scene(["armchair", "sofa"])
    assert "chair" in alone["armchair"] and "couch" in alone["sofa"]
    crowded = names_in_scene(["armchair", "chair", "sofa"])
    assert "chair" not in crowded["armchair"]
    assert crowded["chair"][0] == "chair"  # a label always keeps its own name


def test_two_labels_with_one_shared_synonym_both_lose_it():
    names = names_in_scene(["desk", "table"])  # each is the other's synonym
    assert names["desk"] == ("desk", "writing desk")
    assert names["table"] == ("table",)


def test_the_table_is_lower_case_and_never_lists_a_label_as_its_own_synonym():
    for label, others in SYNONYMS.items():
        assert label == label.lower() and label not in others
        assert all(o == o.lower() for o in others)
    assert synonyms("Sofa") == SYNONYMS["sofa"] and synonyms("piano") == ()
