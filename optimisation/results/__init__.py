"""What a study leaves on disk: the case recorder, the typed reader of its rows, the
provenance document (study.resolved.yaml) and the one atomic file writer."""
