"""Problem files (TOML) and the registry of named problems."""
