; expect: 2:2 expected `define`, found `domain`
(domain blocks
  (:predicates (on ?x ?y)))
