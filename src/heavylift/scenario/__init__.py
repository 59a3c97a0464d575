"""The scenario: schema, defaults and the one place where YAML becomes typed objects."""
