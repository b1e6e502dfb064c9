"""PNG frames for methods run outside the toolkit (``rliac-data export --format png``)."""
