"""Adapters that declare models given in other libraries' layouts through the DSL."""
