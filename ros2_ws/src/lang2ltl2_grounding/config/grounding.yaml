# Parameters of the grounding package's nodes: srer, lt, reg, spg and the grounding
# orchestrator. Loaded by the project's launcher (`make up`) and by launch/lang2ltl2.launch.py,
# for these node names in any namespace. Every value here is the node's default; change one
# here, or per run with `make up PARAMS="lt.beam_size:=1"` / `ros2 launch ... ` overrides.
#
# The backend vocabulary, the same on every module node: backend ("embedded": offline, the
# shipped models; "remote": an OpenAI-compatible HTTP API), base_url, model, api_key_env,
# timeout_s, max_retries (used by the remote backend only).
/**/srer:
  ros__parameters:
    backend: embedded
    model_dir: ""            # embedded: folder holding tagger.pt; "" = the shipped model
    base_url: ""
    model: ""
    api_key_env: OPENAI_API_KEY
    timeout_s: 30.0
    max_retries: 3
/**/lt:
  ros__parameters:
    backend: embedded
    model_dir: ""            # embedded: folder of the weights; "" = the shipped ensemble
    min_confidence: 0.5      # embedded: refuse translations below this mean token probability
    beam_size: 1             # embedded: beams of the constrained search (1: greedy)
    torch_threads: 1         # embedded: torch CPU threads (1: no stalls on a shared CPU; 0: torch's default)
    base_url: ""
    model: ""
    api_key_env: OPENAI_API_KEY
    timeout_s: 30.0
    max_retries: 3
/**/reg:
  ros__parameters:
    backend: embedded        # all-MiniLM-L6-v2, or a remote /embeddings model
    top_k: 10                # candidates per phrase when a request asks for 0 (paper: 10)
    min_similarity: 0.35     # best cosine below which a phrase matches no landmark
    text_mode: both          # landmark texts embedded: both, text, description
    cache_dir: ~/.cache/lang2ltl2/embeddings  # landmark embedding cache ($LANG2LTL2_CACHE_DIR overrides); "" = none
    base_url: ""
    model: ""
    api_key_env: OPENAI_API_KEY
    timeout_s: 30.0
    max_retries: 3
/**/spg:
  ros__parameters:
    backend: embedded        # embeds unknown relation phrases (loads on first need)
    max_distance_m: 50.0     # figure-to-ground limit (paper: 50 m outdoors, 2 m indoors)
    spatial_search: true     # also take landmarks within max_distance_m of a ground as figure candidates
    min_similarity: 0.35     # spatial search: nearby landmarks scoring below this are no candidates (as reg)
    text_mode: both          # spatial search: as on reg (the same embedding cache entry)
    cache_dir: ~/.cache/lang2ltl2/embeddings  # reg's landmark embedding cache ($LANG2LTL2_CACHE_DIR overrides); "" = none
    base_url: ""
    model: ""
    api_key_env: OPENAI_API_KEY
    timeout_s: 30.0
    max_retries: 3
/**/grounding:
  ros__parameters:
    # The module nodes' services, relative to the graph's namespace.
    srer_service: srer/recognize
    lt_service: lt/translate
    reg_service: reg/ground
    spg_service: spg/ground
    service_timeout_s: 30.0  # seconds to wait for each module node's answer
    top_k: 10                # landmark candidates kept per phrase (paper: 10)
    executor_threads: 4      # threads of the node's MultiThreadedExecutor
    # Acceptance (core/acceptance.py): refuse a command unless every part clears its check;
    # thresholds calibrated by `python -m lang2ltl2_eval.acceptance_calibration`.
    min_translation_confidence: 0.84  # the lifted translation's confidence
    min_grounding_similarity: 0.35    # each phrase's best landmark and each symbol's choice
    require_verb: true                # a verb outside the places (refuses word soup)
    require_word_phrases: true        # places are phrases of the command, made of words
    server_check_period_s: 0.5  # a pending call checks its module node is still up
    ambiguity_margin: 0.05   # candidates within this score of the chosen landmark are its alternatives
