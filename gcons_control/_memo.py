"""Per-network memo (private): modules never write into a network's state."""

import weakref

__all__ = []


class NetworkMemo:
    """Results a module keeps per network, by key (weak keys: they live as long as it)."""

    def __init__(self):
        self._store = weakref.WeakKeyDictionary()

    def get(self, net, key, compute):
        try:
            d = self._store[net]
        except (KeyError, TypeError):
            # every memoized computation is of a network: say so, typed (once)
            from ._validation import check_network
            check_network(net, equitable=False)
            d = self._store.setdefault(net, {})
        if key not in d:
            d[key] = compute()
        return d[key]
