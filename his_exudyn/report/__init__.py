"""Reports: figures, tables (Markdown, CSV, JSON)."""
