"""Lifted translation (LT): lifted command -> lifted LTL in Spot infix (ROS-free).

Public entry points: ``translator.make_translator(backend, **options)`` ("embedded" |
"remote"), ``translator.EmbeddedTranslator`` and ``remote.RemoteTranslator`` (``translate``,
``translate_batch``), ``train.train``, ``evaluate.run_evaluation``.
"""
