"""Raw access to a ROS 2 recording: an MCAP file or a rosbag2 directory, messages per topic.

MCAP files (``.mcap``) are read with the ``mcap`` package, whatever their profile: ROS 2
messages (CDR encoding, as ``ros2 bag record`` and Foxglove write them) and JSON messages
(as ``uwsnake export --format mcap`` writes them). rosbag2 directories (``metadata.yaml``
with sqlite3 or MCAP storage) and bare ``.db3`` files are read with ``rosbags``. CDR
messages are decoded with the ``rosbags`` type store of the standard ROS 2 messages (their
layout has not changed between distributions), not with the definitions the file embeds:
a bag from a ROS 2 that stores none (sqlite3 before Iron) reads the same way. Both packages
are the optional extra ``ros`` (:data:`INSTALL_HINT`).
"""

from __future__ import annotations

import functools
import json
import os
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

from uwsnake.identification.data import LogError

__all__ = ["INSTALL_HINT", "Recording", "Topic", "is_ros_log", "message_type", "read_recording"]

#: What to install for reading ROS 2 logs (the ``ros`` extra).
INSTALL_HINT = (
    "reading a ROS 2 log or an MCAP file needs the packages rosbags and mcap: "
    "pip install 'uwsnake[ros]'"
)


@dataclass(frozen=True)
class Topic:
    """One topic of a recording.

    Parameters
    ----------
    name : str
        The topic, e.g. ``/joint_states``.
    msgtype : str
        Its message type, ``package/msg/Type`` (:func:`message_type`).
    encoding : str
        The message encoding: ``cdr`` (ROS 2) or ``json``.
    messages : tuple of (int, bytes)
        (log time [ns], serialised message), in log-time order; empty for a topic whose
        type was not asked for.
    """

    name: str
    msgtype: str
    encoding: str
    messages: tuple[tuple[int, bytes], ...] = ()


@dataclass(frozen=True)
class Recording:
    """The topics of one recording and, for a file uwsnake wrote, the robot it records.

    Parameters
    ----------
    path : Path
        The file or directory.
    topics : dict of str to Topic
        Every topic, by name.
    parameters : dict or None
        The ``parameters`` metadata record of uwsnake (the :class:`~uwsnake.params.SnakeParams`
        fields), decoded; None in a log that uwsnake did not write.
    """

    path: Path
    topics: dict[str, Topic]
    parameters: dict | None = None

    def decode(self, topic: Topic) -> list[tuple[int, object]]:
        """The messages of ``topic`` as (log time [ns], message) in log-time order.

        A JSON message is a dict; a CDR message a ``rosbags`` message object (attributes).

        Parameters
        ----------
        topic : Topic
            A topic of ``topics``, with its messages read.

        Returns
        -------
        list of (int, object)
            (log time [ns], decoded message) per message.

        Raises
        ------
        LogError
            Naming the file and the topic: an encoding other than CDR or JSON, a type the
            type store does not know, or a message that does not decode.
        """
        where = f"{self.path}: topic {topic.name}"
        if topic.encoding == "json":
            decode = json.loads
        elif topic.encoding == "cdr":
            store = _typestore()
            if topic.msgtype not in store.fielddefs:
                raise LogError(f"{where}: no ROS 2 definition of {topic.msgtype!r} to decode")
            decode = functools.partial(_deserialize_cdr, store, topic.msgtype)
        else:
            raise LogError(
                f"{where}: message encoding {topic.encoding!r}; valid: cdr (ROS 2) or json"
            )
        decoded = []
        for k, (stamp, raw) in enumerate(topic.messages):
            try:
                decoded.append((stamp, decode(raw)))
            except Exception as error:  # any decoder failure is a corrupt message
                raise LogError(f"{where}: message {k} does not decode: {error}") from None
        return decoded


def _deserialize_cdr(store, msgtype: str, raw: bytes) -> object:
    return store.deserialize_cdr(raw, msgtype)


@functools.cache
def _typestore():
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError as error:
        raise ImportError(INSTALL_HINT) from error
    return get_typestore(Stores.LATEST)


def message_type(name: str) -> str:
    """``name`` as ``package/msg/Type``: ROS 1 style ``package/Type`` gets the ``msg``.

    Parameters
    ----------
    name : str
        A message type, ``package/Type`` or ``package/msg/Type``.

    Returns
    -------
    str
        ``package/msg/Type`` (any other form unchanged).
    """
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


def is_ros_log(path: str | Path) -> bool:
    """Whether ``path`` is an MCAP or ``.db3`` file or a rosbag2 directory.

    Parameters
    ----------
    path : str or Path
        A file or directory (need not exist).

    Returns
    -------
    bool
        A directory with a ``metadata.yaml``, or a name ending in ``.mcap`` or ``.db3``.
    """
    path = Path(path)
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    return path.suffix in (".mcap", ".db3")


def read_recording(path: str | os.PathLike, keep: Collection[str]) -> Recording:
    """Read the topic list of a recording and the messages of the topics of types ``keep``.

    Parameters
    ----------
    path : str or Path
        An ``.mcap`` or ``.db3`` file or a rosbag2 directory.
    keep : collection of str
        Message types (``package/msg/Type``) whose messages are read.

    Returns
    -------
    Recording
        Every topic, the messages of those of a type in ``keep``, and uwsnake's parameters.

    Raises
    ------
    ImportError
        Without the ``ros`` extra (:data:`INSTALL_HINT`).
    LogError
        If the path is missing or not a readable recording (naming it).
    """
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such file or directory")
    if path.suffix == ".mcap" and path.is_file():
        return _read_mcap(path, set(keep))
    return _read_rosbag2(path, set(keep))


def _read_mcap(path: Path, keep: set[str]) -> Recording:
    try:
        from mcap.exceptions import McapError
        from mcap.reader import make_reader
    except ImportError as error:
        raise ImportError(INSTALL_HINT) from error
    offset = [0]
    try:
        with path.open("rb") as stream:
            try:
                topics, messages, parameters = _mcap_contents(make_reader(stream), keep)
            except Exception:
                offset[0] = stream.tell()
                raise
    except (McapError, OSError, ValueError, EOFError) as error:  # CRC errors are ValueErrors
        raise LogError(
            f"{path}: not a readable MCAP file (near byte {offset[0]}: {_reason(error)})"
        ) from None
    except Exception as error:  # noqa: BLE001 - a decompressor's own error (zstd, lz4): corrupt
        raise LogError(
            f"{path}: not a readable MCAP file (a corrupt compressed chunk before byte "
            f"{offset[0]}: {_reason(error)})"
        ) from None
    return Recording(path, _with_messages(topics, messages), parameters)


def _mcap_contents(reader, keep: set[str]) -> tuple[dict, dict, dict | None]:
    """The topics, the messages of the kept types and uwsnake's parameters of an MCAP."""
    summary = reader.get_summary()
    topics: dict[str, Topic] = {}
    messages: dict[str, list] = {}
    if summary is not None:
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            _add_topic(topics, channel.topic, schema, channel.message_encoding)
    wanted = [name for name, topic in topics.items() if topic.msgtype in keep]
    if summary is None or wanted:  # no index: one pass over everything
        stream_topics = wanted if summary is not None else None
        for schema, channel, message in reader.iter_messages(topics=stream_topics):
            _add_topic(topics, channel.topic, schema, channel.message_encoding)
            if topics[channel.topic].msgtype in keep:
                messages.setdefault(channel.topic, []).append((message.log_time, message.data))
    return topics, messages, _uwsnake_parameters(reader.iter_metadata())


def _reason(error: BaseException) -> str:
    """The error as one line: its type and its first line."""
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__


def _add_topic(topics: dict[str, Topic], name: str, schema, encoding: str) -> None:
    if name not in topics:
        msgtype = message_type(schema.name) if schema is not None else "(no schema)"
        topics[name] = Topic(name, msgtype, encoding)


def _with_messages(topics: dict[str, Topic], messages: dict[str, list]) -> dict[str, Topic]:
    return {
        name: Topic(topic.name, topic.msgtype, topic.encoding, tuple(messages.get(name, ())))
        for name, topic in topics.items()
    }


def _uwsnake_parameters(records) -> dict | None:
    """The ``parameters`` record of an MCAP that uwsnake wrote (values as JSON text)."""
    for record in records:
        if record.name == "parameters":
            values = {}
            for key, text in record.metadata.items():
                try:
                    values[key] = json.loads(text)
                except json.JSONDecodeError:  # strings are stored as they are
                    values[key] = text
            return values
    return None


def _read_rosbag2(path: Path, keep: set[str]) -> Recording:
    try:
        from rosbags.rosbag2 import Reader, ReaderError
    except ImportError as error:
        raise ImportError(INSTALL_HINT) from error
    try:
        with Reader(path) as reader:
            topics: dict[str, Topic] = {}
            for connection in reader.connections:
                if connection.topic not in topics:
                    encoding = getattr(connection.ext, "serialization_format", "cdr")
                    msgtype = message_type(connection.msgtype)
                    topics[connection.topic] = Topic(connection.topic, msgtype, encoding)
            wanted = [c for c in reader.connections if topics[c.topic].msgtype in keep]
            messages: dict[str, list] = {}
            if wanted:
                for connection, stamp, raw in reader.messages(connections=wanted):
                    messages.setdefault(connection.topic, []).append((stamp, bytes(raw)))
    except (ReaderError, OSError, ValueError) as error:
        raise LogError(f"{path}: not a readable rosbag2 recording ({_reason(error)})") from None
    except Exception as error:  # noqa: BLE001 - sqlite3 or a decompressor on a damaged file
        raise LogError(
            f"{path}: not a readable rosbag2 recording (truncated or corrupt: {_reason(error)})"
        ) from None
    return Recording(path, _with_messages(topics, messages))
