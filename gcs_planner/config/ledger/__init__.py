"""Tower ledgers (CSV, KML/KMZ) read as site data: rows, cells, headings from the line, ground from a DEM."""
