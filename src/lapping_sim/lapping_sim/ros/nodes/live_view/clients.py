"""What the live view offered each WebSocket client: the server calls on_subscribe and
on_unsubscribe from its own threads, the relay counts what it logs on each channel, and a
client's `offered` is the messages logged on its channels while it was subscribed to them.
The foxglove-sdk keeps a client's outgoing messages in a queue of its own
(`client_backlog`) and drops that client's oldest when it is full, so a client that falls
behind loses its own messages only; how many it lost the sdk (0.30) does not report."""

import threading


class ClientLedger:
    """on_subscribed(channel_id), if given, is called when a client subscribes to a channel."""

    def __init__(self, on_subscribed=None):
        self.on_subscribed = on_subscribed
        self.lock = threading.Lock()
        self.logged = {}        # channel id -> messages logged on it
        self.since = {}         # (client id, channel id) -> logged[channel] at subscribe
        self.closed = {}        # client id -> offered on channels it left
        self.connected = set()  # clients with a subscription now
        self.seen = 0           # clients that ever subscribed

    def count(self, channel_id):
        with self.lock:
            self.logged[channel_id] = self.logged.get(channel_id, 0) + 1

    def on_subscribe(self, client, channel):
        with self.lock:
            if client.id not in self.connected and client.id not in self.closed:
                self.seen += 1
            self.connected.add(client.id)
            self.since[(client.id, channel.id)] = self.logged.get(channel.id, 0)
        if self.on_subscribed is not None:
            self.on_subscribed(channel.id)

    def on_unsubscribe(self, client, channel):
        with self.lock:
            start = self.since.pop((client.id, channel.id), None)
            if start is not None:
                self.closed[client.id] = (self.closed.get(client.id, 0)
                                          + self.logged.get(channel.id, 0) - start)
            if not any(c == client.id for c, _ in self.since):
                self.connected.discard(client.id)

    def offered(self):
        """{client id: messages offered so far}, for every client that subscribed."""
        with self.lock:
            out = dict(self.closed)
            for (client, channel), start in self.since.items():
                out[client] = out.get(client, 0) + self.logged.get(channel, 0) - start
            return out

    def subscribed(self):
        with self.lock:
            return len(self.connected)
