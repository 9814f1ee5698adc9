"""Scene presets shipped with warpcell (TOML files)."""
