; expect: 9:1 expected `(` starting a domain section, or `)`, found end of input
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x))
  (:action unstack
    :parameters (?x ?y)
    :precondition (and (on ?x ?y) (clear ?x))
    :effect (and (clear ?y) (not (on ?x ?y))))
