"""Settings of the whole test session."""


def pytest_collection_modifyitems(items):
    # The acceptance tests (tests/acceptance/, marked slow) run last, as they did when they
    # sorted after the unit test folders: they hold whole scenes and grow this process, and
    # every command tests/corpus forks from it reports that high-water mark as its own peak
    # memory (wait4's ru_maxrss), past the corpus's 500 MB bound.
    items.sort(key=lambda item: item.get_closest_marker("slow") is not None)
