"""The scene- and language-conditioned cVAE (paper section 4) and generation from it.

Heavy parts (torch, transformers) load when used, never at import.
"""
