"""The sweep machinery: the grid (:mod:`.grid`), one run (:mod:`.runner`), where runs execute
(:mod:`.executors`), the append-only results file (:mod:`.results`) and the report
(:mod:`.aggregate`, :mod:`.plots`)."""
