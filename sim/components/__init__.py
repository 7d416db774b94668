"""The simulated side's built-in components, plugins like a third party's: car models (``unicycle``, ``replay``)
and sensors (``state``, the camera ``shim``, the ``rendered`` camera); ``standard`` holds their factories, the entry
points of ``quadtrack.cars`` and ``quadtrack.sensors``."""
