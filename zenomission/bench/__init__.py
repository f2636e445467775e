"""``zenomission bench``: scenario families, missions in parallel, and the report."""
