; expect: 7:12 duplicate action `pick`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x) (handempty) (holding ?x))
  (:action pick :parameters (?x)
    :precondition (clear ?x) :effect (holding ?x))
  (:action pick :parameters (?x)
    :precondition (handempty) :effect (holding ?x)))
