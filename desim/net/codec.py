"""Encoding and decoding of the radio's messages against the network's geo-reference.

Positions go to lat/lon through the SUMO network's projection, or from the documented default origin
(desim.messages.geo) for networks without one. The reference is read from SUMO at first use (SUMO
must be running by then).
"""

from collections.abc import Callable

from desim import messages


class Codec:
    """BSM and superframe bytes <-> values, with the run's geo-reference."""

    def __init__(self, geo_origin_deg: Callable[[], tuple[float, float] | None]):
        self._origin = geo_origin_deg
        """SumoBridge.geo_origin_deg: (lat, lon) of the network origin, or None."""
        self._geo: messages.GeoReference | None = None
        self._decoders: dict[str, Callable[[bytes], object]] = {}
        """Applications' message classes -> their payload decoder (desim.apps)."""

    def add_class(self, cls: str, decode: Callable[[bytes], object]) -> None:
        """Decode an application's message class with `decode` (bytes -> value; ValueError if malformed)."""
        self._decoders[cls] = decode

    @property
    def geo(self) -> messages.GeoReference:
        if self._geo is None:
            origin = self._origin()
            self._geo = messages.GeoReference() if origin is None else messages.GeoReference(*origin)
        return self._geo

    def encode_superframe(self, superframe: messages.Superframe) -> bytes:
        return messages.encode_superframe(superframe, self.geo)

    def decoder(self, cls: str, now_s: float) -> Callable[[bytes], object]:
        """Decoder of a class; secMark becomes an absolute time before now_s (J2735: ms in the minute)."""
        if cls in self._decoders:
            return self._decoders[cls]
        geo = self.geo
        if cls == "bsm":
            return lambda data: messages.decode_bsm(data, geo, now_s)
        return lambda data: messages.decode_superframe(data, geo, now_s)
