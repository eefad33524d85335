"""The Raspberry Pi controller: link, pose estimate, fuzzy navigation, field logs."""
