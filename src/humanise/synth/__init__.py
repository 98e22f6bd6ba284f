"""Dataset synthesis: aligning motions with scenes (align), referring sentences (language,
relations), seeded shards (pipeline)."""
