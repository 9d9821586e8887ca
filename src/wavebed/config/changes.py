"""What changed between two cases: the keys a bed or a checkpoint was made with and a case now asks."""

from __future__ import annotations




from wavebed.config.options import case_from_dict


def changed_keys(a: dict, b: dict, prefix: str = "") -> list[str]:
    """The dotted keys whose values differ between two nested case dicts (a key one lacks too)."""
    found = []
    for key in sorted(set(a) | set(b)):
        x, y = a.get(key), b.get(key)
        if isinstance(x, dict) and isinstance(y, dict):
            found += changed_keys(x, y, f"{prefix}{key}.")
        elif x != y:
            found.append(f"{prefix}{key}")
    return found


_ABSENT = object()


def changed_since(now: dict, recorded: dict, sections: set[str]) -> list[str]:
    """The dotted keys of ``sections`` in which the case dict ``now`` differs from ``recorded``, the
    one a bed file or a checkpoint was made for; a key ``recorded`` lacks is left out while its
    value is still its default: a later version added it, and its default keeps what the earlier
    one did (so upgrading does not orphan a user's beds and checkpoints). Nothing recorded:
    ["unknown"]."""
    if not recorded:
        return ["unknown"]
    defaults = case_from_dict({}, "defaults").model_dump(mode="json", include=sections)

    def lookup(data: dict, dotted: str):
        for part in dotted.split("."):
            if not isinstance(data, dict) or part not in data:
                return _ABSENT
            data = data[part]
        return data

    return [key for key in changed_keys(now, recorded)
            if not (lookup(recorded, key) is _ABSENT and lookup(now, key) == lookup(defaults, key))]
