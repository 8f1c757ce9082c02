"""The live view node (node.py): every rig topic of its namespace over the Foxglove WebSocket
protocol; the relay thread that feeds the server (relay.py), the min/max decimation of the
sample chunks (decimate.py) and what each WebSocket client was offered (clients.py)."""
