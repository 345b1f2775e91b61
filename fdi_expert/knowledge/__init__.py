"""The knowledge base: YAML schema, loading and validation, building from signatures, isolability."""
