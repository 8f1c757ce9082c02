"""The recorder node (node.py) and publisher_choice (which publishers of a topic it records)."""
