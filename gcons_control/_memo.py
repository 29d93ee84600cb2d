"""Per-network memo (private): modules never write into a network's state."""

import weakref

__all__ = []


class NetworkMemo:
    """Results an algorithm module keeps per network, keyed by arguments.

    A module owns its memo (``_memo = NetworkMemo()``); entries live as long
    as the network (weak keys), so nothing is written into the network.
    """

    def __init__(self):
        self._store = weakref.WeakKeyDictionary()

    def get(self, net, key, compute):
        # every memoized computation is of a network: say so, typed
        from ._validation import check_network
        check_network(net, equitable=False)
        d = self._store.get(net)
        if d is None:
            d = self._store[net] = {}
        if key not in d:
            d[key] = compute()
        return d[key]
