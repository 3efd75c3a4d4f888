; expect: 6:47 action `stack` changes derived predicate `above`
(define (domain blocks)
  (:requirements :derived-predicates)
  (:predicates (on ?x ?y) (above ?x ?y))
  (:derived (above ?x ?y) (on ?x ?y))
  (:action stack :parameters (?x ?y) :effect (above ?x ?y)))
