"""The remote captioner: an OpenAI-compatible vision model describes a landmark's image.

:class:`RemoteCaptioner` is a ``semantic_map.core.captioning.Captioner``: it sends one image
(PNG, as a ``data:`` URI, through :meth:`~lang2ltl2_grounding.core.remote_http.
OpenAICompatibleClient.chat_with_image`) with the paper's question (:data:`CAPTION_QUESTION`:
what the landmark is, its colour, any text on it) and stores the answer as one caption whose
source is ``remote:<model>``. It is registered as the ``remote`` entry point of the group
``semantic_map.captioners``, so ``lang2ltl2 map caption DIR --captioners remote --base-url URL
--model NAME`` uses it without semantic_map importing this package. Captions it wrote stay in
the map: later offline runs keep them.

An answer that is empty, or only a refusal ("I can't ..."), raises RemoteBackendError; a long
one is cut at :data:`MAX_CAPTION_CHARACTERS` at a sentence or word end. The key's value never
appears in a caption or a message (the client's ``redact``).
"""

from __future__ import annotations

import re

import cv2
import numpy as np
from semantic_map.core.model import Caption

from lang2ltl2_grounding.core.errors import RemoteBackendError
from lang2ltl2_grounding.core.remote_http import (
    DEFAULT_API_KEY_ENV,
    OpenAICompatibleClient,
    RemoteOptions,
)

__all__ = ["CAPTION_QUESTION", "MAX_CAPTION_CHARACTERS", "RemoteCaptioner"]

#: The question asked about every image (the paper's: what it is, its colour, any text).
CAPTION_QUESTION = (
    "This image shows a landmark a robot may be sent to. Describe the landmark in one short "
    "sentence: what it is, its colour, and any text written on it (quote the text exactly). "
    "Answer with the sentence only."
)
#: Captions longer than this are cut (at a sentence or word end).
MAX_CAPTION_CHARACTERS = 300

_REFUSAL = re.compile(r"^\s*(i('| a)m sorry|sorry|i can(no|')t|i am unable|i'm unable|"
                      r"as an ai)\b", re.IGNORECASE)


def _trim(text: str) -> str:
    text = re.sub(r"\s+", " ", text).strip().strip('"').strip()
    if len(text) <= MAX_CAPTION_CHARACTERS:
        return text
    cut = text[:MAX_CAPTION_CHARACTERS]
    end = max(cut.rfind(". "), cut.rfind("! "), cut.rfind("? "))
    return cut[:end + 1] if end > 40 else cut.rsplit(" ", 1)[0]


class RemoteCaptioner:
    """Caption images with an OpenAI-compatible vision chat model (module docstring).

    Args:
        base_url: the API root, e.g. ``http://127.0.0.1:8000/v1``.
        model: the vision model's name; the captions' source is ``remote:<model>``.
        api_key_env: the environment variable holding the key (unset: no Authorization).
        timeout_s: the timeout of one request; retries follow the client's policy.
        client: a ready client (tests); ``base_url`` and the rest are then ignored.

    """

    def __init__(self, base_url: str = "", model: str = "",
                 api_key_env: str = DEFAULT_API_KEY_ENV, timeout_s: float = 60.0,
                 max_retries: int = 2, client: OpenAICompatibleClient | None = None) -> None:
        self.client = client or OpenAICompatibleClient(RemoteOptions(
            base_url=base_url, model=model, api_key_env=api_key_env, timeout_s=timeout_s,
            max_retries=max_retries))
        self.source = f"remote:{self.client.options.model}"

    def describe(self, image: bytes, mime_type: str = "image/png") -> str:
        """Return the model's one-sentence description of an encoded image."""
        answer = self.client.chat_with_image(CAPTION_QUESTION, image, mime_type,
                                             temperature=0, max_tokens=120)
        text = _trim(self.client.redact(answer))
        if not text or _REFUSAL.match(text):
            quoted = text[:80] or "an empty answer"
            raise RemoteBackendError(
                f"the vision model {self.client.options.model!r} at "
                f"{self.client.options.base_url} gave no description ({quoted!r}); check "
                "that the model accepts images")
        return text

    def caption(self, image: np.ndarray, kind: str = "snapshot") -> list[Caption]:
        """Return the model's description of one BGR image as a ``remote:<model>`` caption."""
        ok, encoded = cv2.imencode(".png", image)
        if not ok:
            raise RemoteBackendError("OpenCV could not encode the image as PNG for the remote "
                                     "captioner; check the image file")
        return [Caption(self.describe(encoded.tobytes()), self.source)]
